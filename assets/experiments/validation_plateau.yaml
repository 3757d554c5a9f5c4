# The candidate classic set (out/cand_plateau) on validation scenes 1000-1023 at its own bars
# (chosen by validation_plateau_bar0.yaml), with and without the sensor's depth noise: against
# the shipped set's rows in docs/results/validation_gap.json (the same missions otherwise).
name: val_plateau
scenes: {seeds: [1000, 1001, 1002, 1003, 1004, 1005, 1006, 1007, 1008, 1009, 1010, 1011, 1012, 1013, 1014, 1015, 1016, 1017, 1018, 1019, 1020, 1021, 1022, 1023]}
targets: [chair, sofa, table, bed, toilet, door]
perception: [ours]
planners: [rrtconnect]
exploration: frontier
depth_noise: [false, true]
second_look: 0.5
plan_seed: 0
models: out/cand_plateau
style: classic
