# The same validation missions as validation_bar0_r20.yaml with depth noise on: a check of the
# bars chosen on the noise-free sweep, by replay, not a choice:
# `privnav run assets/experiments/validation_bar0_r20_noise.yaml --out out/val_bar0_r20_noise --workers 2`.
name: validation_class_bars_noise
scenes: {seeds: [1000, 1001, 1002, 1003, 1004, 1005, 1006, 1007, 1008, 1009, 1010, 1011, 1012, 1013, 1014, 1015, 1016, 1017, 1018, 1019, 1020, 1021, 1022, 1023]}
targets: [chair, sofa, table, bed, toilet, door]
perception: [oracle, ours]
planners: [rrtconnect]
exploration: frontier
depth_noise: [true]
plan_seed: 0
min_confidence: 0.0
style: classic
models: assets/models/classic
