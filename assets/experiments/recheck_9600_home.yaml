# A re-check of the home-style set's headline rows on scene seeds 9600-9607 (1 to 4 rooms, two
# of each; no choice and no run had used them before) dressed in `home`: `ours` and the oracle
# with the home set (assets/models/home then, assets/models since round 27) and its bars, under the default exploration with the thin-margin
# fallback. The shipped set's rows on the same seeds are recheck_9600.yaml. `privnav run
# assets/experiments/recheck_9600_home.yaml --out out/recheck_9600_home --workers 2`.
name: recheck_9600_home
scenes: {seeds: [9600, 9601, 9602, 9603, 9604, 9605, 9606, 9607]}
targets: [chair, sofa, table, bed, toilet, door]
perception: [ours, oracle]
planners: [rrtconnect]
exploration: frontier
plan_seed: 0
style: home
