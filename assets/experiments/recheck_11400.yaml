# A re-check of the shipped set's headline rows on scene seeds 11400-11411 (1 to 4 rooms, three
# of each), which no choice and no run had used before, run once after the class-aware
# confidence bars (round 20): `ours` and the oracle, with and without depth noise, the default
# exploration.
# `privnav run assets/experiments/recheck_11400.yaml --out out/recheck_11400 --workers 2`.
name: recheck_11400
scenes: {seeds: [11400, 11401, 11402, 11403, 11404, 11405, 11406, 11407, 11408, 11409, 11410, 11411]}
targets: [chair, sofa, table, bed, toilet, door]
perception: [ours, oracle]
planners: [rrtconnect]
exploration: frontier
depth_noise: [false, true]
plan_seed: 0
style: classic
models: assets/models/classic
