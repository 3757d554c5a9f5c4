# A re-check of the shipped set's headline rows on scene seeds 11300-11311 (1 to 4 rooms, three
# of each), which no choice and no run had used before, run once after the class-aware
# confidence bars (round 20): `ours` and the oracle, with and without depth noise, the default
# exploration.
# `privnav run assets/experiments/recheck_11300.yaml --out out/recheck_11300 --workers 2`.
name: recheck_11300
scenes: {seeds: [11300, 11301, 11302, 11303, 11304, 11305, 11306, 11307, 11308, 11309, 11310, 11311]}
targets: [chair, sofa, table, bed, toilet, door]
perception: [ours, oracle]
planners: [rrtconnect]
exploration: frontier
depth_noise: [false, true]
plan_seed: 0
style: classic
models: assets/models/classic
