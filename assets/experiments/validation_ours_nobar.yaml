# validation.yaml's ours row alone (scenes 1000-1023, no bar, the default second look on): the
# check that re-chose refine3d's bar after the second look (docs/results/validation_second_look.json,
# docs/results/min_confidence_second_look.json); the shipped bar was kept.
name: validation_ours_nobar
scenes: {seeds: [1000, 1001, 1002, 1003, 1004, 1005, 1006, 1007, 1008, 1009, 1010, 1011, 1012, 1013, 1014, 1015, 1016, 1017, 1018, 1019, 1020, 1021, 1022, 1023]}
targets: [chair, sofa, table, bed, toilet, door]
perception: [ours]
planners: [rrtconnect]
exploration: frontier
plan_seed: 0
min_confidence: 0.0
style: classic
models: assets/models/classic
