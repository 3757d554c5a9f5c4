# Round 28: the set shipped in round 27 (out/set_r27, a copy of assets/models at 1d83745) with
# its own bars on home validation 1000-1023, noise-free: the loop's figure that
# validation_r28.yaml's first row compares with (the decision was the bars' chosen score).
name: val_r28_r27set
scenes: {seeds: [1000, 1001, 1002, 1003, 1004, 1005, 1006, 1007, 1008, 1009, 1010, 1011, 1012, 1013, 1014, 1015, 1016, 1017, 1018, 1019, 1020, 1021, 1022, 1023]}
targets: [chair, sofa, table, bed, toilet, door]
perception: [ours]
planners: [rrtconnect]
exploration: frontier
plan_seed: 0
models: out/set_r27
style: home
