# As validation_noise.yaml, with the raw noisy depth (depth_filter: false): the oracle and
# ours on validation scenes 1000-1023 before the driver's filter (docs/results/validation_noise.json).
name: validation_noise_raw
scenes: {seeds: [1000, 1001, 1002, 1003, 1004, 1005, 1006, 1007, 1008, 1009, 1010, 1011, 1012, 1013, 1014, 1015, 1016, 1017, 1018, 1019, 1020, 1021, 1022, 1023]}
targets: [chair, sofa, table, bed, toilet, door]
perception: [oracle, ours]
planners: [rrtconnect]
exploration: frontier
depth_noise: [true]
depth_filter: false
plan_seed: 0
style: classic
models: assets/models/classic
