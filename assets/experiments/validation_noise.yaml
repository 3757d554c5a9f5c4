# Validation scenes 1000-1023 (never a test scene): the oracle and ours with the sensor's depth
# noise, at the shipped confidence bars, read through the driver's depth filter (the default)
# and raw: where the noise rows lose, and what the filter recovers
# (docs/results/validation_noise.json). The noise-free rows are those of validation.yaml.
name: validation_noise
scenes: {seeds: [1000, 1001, 1002, 1003, 1004, 1005, 1006, 1007, 1008, 1009, 1010, 1011, 1012, 1013, 1014, 1015, 1016, 1017, 1018, 1019, 1020, 1021, 1022, 1023]}
targets: [chair, sofa, table, bed, toilet, door]
perception: [oracle, ours]
planners: [rrtconnect]
exploration: frontier
depth_noise: [true]
plan_seed: 0
style: classic
models: assets/models/classic
