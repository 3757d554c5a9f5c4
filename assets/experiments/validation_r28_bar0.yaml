# The home separable `ours` candidate of round 28 (out/cand_r28: `make models`' command with
# `--model ours --separable`, its 3D refinements retrained on its lifted home maps; commands in
# docs/results/validation_r28.json) on home validation scenes 1000-1023 with no confidence bar,
# as validation_home.yaml chose the shipped set's bars: `privnav choose-confidence
# out/val_r28_bar0/results.jsonl --out out/cand_r28/min_confidence.json`; its `chosen_score`
# for `fused` is the decision figure (README, "Where the speed targets stand": at least the
# shipped `ours`' 0.960, the `chosen_score` in assets/models/min_confidence.json).
name: val_r28_bar0
scenes: {seeds: [1000, 1001, 1002, 1003, 1004, 1005, 1006, 1007, 1008, 1009, 1010, 1011, 1012, 1013, 1014, 1015, 1016, 1017, 1018, 1019, 1020, 1021, 1022, 1023]}
targets: [chair, sofa, table, bed, toilet, door]
perception: [ours]
planners: [rrtconnect]
exploration: frontier
plan_seed: 0
min_confidence: 0.0
models: out/cand_r28
style: home
