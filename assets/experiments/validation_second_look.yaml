# Validation scenes 1000-1023 (never a test scene): ours with and without the sensor's depth
# noise, at the shipped confidence bars, with the second look (MissionConfig.second_look, floor
# 0.5) that chose it (docs/results/validation_second_look.json). The rows without it are
# validation.yaml's at the shipped bars and validation_noise.yaml's filtered noise row.
name: val_second_look
scenes: {seeds: [1000, 1001, 1002, 1003, 1004, 1005, 1006, 1007, 1008, 1009, 1010, 1011, 1012, 1013, 1014, 1015, 1016, 1017, 1018, 1019, 1020, 1021, 1022, 1023]}
targets: [chair, sofa, table, bed, toilet, door]
perception: [ours]
planners: [rrtconnect]
exploration: frontier
depth_noise: [false, true]
second_look: 0.5
plan_seed: 0
style: classic
models: assets/models/classic
