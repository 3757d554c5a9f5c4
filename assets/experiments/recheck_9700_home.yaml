# A last re-check (run once, after this round's note was drafted) of the home-style set's headline rows on scene seeds 9700-9707 (1 to 4 rooms, two
# of each; no choice and no run had used them before) dressed in `home`: `ours` and the oracle
# with the home set (assets/models/home then, assets/models since round 27) and its bars, under the default exploration with the thin-margin
# fallback. `privnav run
# assets/experiments/recheck_9700_home.yaml --out out/recheck_9700_home --workers 2`.
name: recheck_9700_home
scenes: {seeds: [9700, 9701, 9702, 9703, 9704, 9705, 9706, 9707]}
targets: [chair, sofa, table, bed, toilet, door]
perception: [ours, oracle]
planners: [rrtconnect]
exploration: frontier
plan_seed: 0
style: home
