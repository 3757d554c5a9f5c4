# The round 27 classic candidate (out/cand_r27: the separable `ours` on classic scenes) with its
# own bars on validation scenes 1000-1023 in `classic`, depth noise off and on: its decision row
# (README, "Where the speed targets stand": it replaces the classic set's `ours` if its grounding
# F1 without noise is at least that `ours`' 0.955, the rows in docs/results/validation_r25.json).
name: val_r27
scenes: {seeds: [1000, 1001, 1002, 1003, 1004, 1005, 1006, 1007, 1008, 1009, 1010, 1011, 1012, 1013, 1014, 1015, 1016, 1017, 1018, 1019, 1020, 1021, 1022, 1023]}
targets: [chair, sofa, table, bed, toilet, door]
perception: [ours]
planners: [rrtconnect]
exploration: frontier
depth_noise: [false, true]
second_look: 0.5
plan_seed: 0
models: out/cand_r27
style: classic
