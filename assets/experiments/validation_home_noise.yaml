# Validation scenes 1000-1023 dressed in `home` (never a test scene): the home-style set's `ours`
# with the sensor's depth noise, at the set's bars, read through the driver's depth filter (the
# default; docs/results/validation_home_noise.json). The oracle's noisy rows are those of
# validation_noise.yaml.
name: validation_home_noise
scenes: {seeds: [1000, 1001, 1002, 1003, 1004, 1005, 1006, 1007, 1008, 1009, 1010, 1011, 1012, 1013, 1014, 1015, 1016, 1017, 1018, 1019, 1020, 1021, 1022, 1023]}
targets: [chair, sofa, table, bed, toilet, door]
perception: [ours]
planners: [rrtconnect]
exploration: frontier
depth_noise: [true]
plan_seed: 0
style: home
