# Validation scenes 1000-1023 (never a test scene): the candidate model set whose `ours` is the
# separable network (issue 13: `train2d --model ours --separable`, its 3D refinements retrained
# on it) with no confidence bar, noise-free, the default exploration: the sweep its bars are
# chosen on, as validation_bar0_r20.yaml's were for the shipped set (the second look reads the
# shipped bars, copied into the folder, while no bar of its own exists):
# `privnav run assets/experiments/validation_separable.yaml --out out/val_sep --workers 2`, then
# `privnav choose-confidence out/val_sep/results.jsonl --out out/sep_set/min_confidence.json`.
name: validation_separable
scenes: {seeds: [1000, 1001, 1002, 1003, 1004, 1005, 1006, 1007, 1008, 1009, 1010, 1011, 1012, 1013, 1014, 1015, 1016, 1017, 1018, 1019, 1020, 1021, 1022, 1023]}
targets: [chair, sofa, table, bed, toilet, door]
perception: [ours]
planners: [rrtconnect]
exploration: frontier
plan_seed: 0
min_confidence: 0.0
models: out/sep_set
