# A re-check of the shipped set's headline rows on scene seeds 10700-10711 (1 to 4 rooms, three
# of each), which no choice and no run had used before, run once after merge_in_wall was chosen
# on validation: `ours` and the oracle, with and without depth noise, the default exploration.
# `privnav run assets/experiments/recheck_10700.yaml --out out/recheck_10700 --workers 2`.
name: recheck_10700
scenes: {seeds: [10700, 10701, 10702, 10703, 10704, 10705, 10706, 10707, 10708, 10709, 10710, 10711]}
targets: [chair, sofa, table, bed, toilet, door]
perception: [ours, oracle]
planners: [rrtconnect]
exploration: frontier
depth_noise: [false, true]
plan_seed: 0
style: classic
models: assets/models/classic
