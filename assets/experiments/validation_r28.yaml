# The round 28 home candidate (out/cand_r28, validation_r28_bar0.yaml) with its own bars on home
# validation scenes 1000-1023, depth noise off and on: the loop's figures beside its decision
# figure (the `chosen_score` of its bars).
name: val_r28
scenes: {seeds: [1000, 1001, 1002, 1003, 1004, 1005, 1006, 1007, 1008, 1009, 1010, 1011, 1012, 1013, 1014, 1015, 1016, 1017, 1018, 1019, 1020, 1021, 1022, 1023]}
targets: [chair, sofa, table, bed, toilet, door]
perception: [ours]
planners: [rrtconnect]
exploration: frontier
depth_noise: [false, true]
plan_seed: 0
models: out/cand_r28
style: home
