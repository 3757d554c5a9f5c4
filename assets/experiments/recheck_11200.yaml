# A second re-check of the headline rows on scene seeds 11200-11211 (1 to 4 rooms, three of
# each), which no choice and no run had used before, run once at round 19's end, after
# 11100-11111: `ours` and the oracle, noise-free, the default exploration.
# `privnav run assets/experiments/recheck_11200.yaml --out out/recheck_11200 --workers 2`.
name: recheck_11200
scenes: {seeds: [11200, 11201, 11202, 11203, 11204, 11205, 11206, 11207, 11208, 11209, 11210, 11211]}
targets: [chair, sofa, table, bed, toilet, door]
perception: [ours, oracle]
planners: [rrtconnect]
exploration: frontier
depth_noise: [false]
plan_seed: 0
style: classic
models: assets/models/classic
