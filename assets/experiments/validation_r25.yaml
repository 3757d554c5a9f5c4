# The shipped classic set of round 25 (the re-run `ours`, its refinements and its bars, chosen
# by validation_r25_bar0.yaml and validation_r25_bar0_look.yaml) on validation scenes
# 1000-1023 at its own bars, with and without the sensor's depth noise: against the previous
# set's rows on the same missions (docs/results/validation_plateau.json). A check, not a
# choice: the re-run was shipped whatever it scored.
name: val_r25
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
