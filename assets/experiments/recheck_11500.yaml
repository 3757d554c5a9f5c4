# A re-check of the shipped set's headline rows on scene seeds 11500-11523 (1 to 4 rooms, six
# of each), which no choice and no run had used before, run once after the go stage's second
# drive to goals whose drive failed (round 21): `ours` and the oracle, with and without depth
# noise, the default exploration.
# `privnav run assets/experiments/recheck_11500.yaml --out out/recheck_11500 --workers 2`.
name: recheck_11500
scenes: {seeds: [11500, 11501, 11502, 11503, 11504, 11505, 11506, 11507, 11508, 11509, 11510, 11511, 11512, 11513, 11514, 11515, 11516, 11517, 11518, 11519, 11520, 11521, 11522, 11523]}
targets: [chair, sofa, table, bed, toilet, door]
perception: [ours, oracle]
planners: [rrtconnect]
exploration: frontier
depth_noise: [false, true]
plan_seed: 0
style: classic
models: assets/models/classic
