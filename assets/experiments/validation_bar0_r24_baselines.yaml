# Validation scenes 1000-1023 (never a test scene): the three baselines with no confidence bar,
# noise-free, the default exploration, on round 24's baseline checkpoints (the plateau recipe
# `ours` ships with): the sweep the fused bar (then envs.mission.MIN_CONFIDENCE, now the classic set's
# assets/models/classic/min_confidence.json; pooled over the
# three, with bars of a class's own) is chosen on:
# `privnav run assets/experiments/validation_bar0_r24_baselines.yaml --out out/val_bar0_r24_baselines --workers 2`, then
# `privnav choose-confidence out/val_bar0_r24_baselines/results.jsonl --out docs/results/min_confidence_r24_fused.json`.
name: validation_bar0_r24_baselines
scenes: {seeds: [1000, 1001, 1002, 1003, 1004, 1005, 1006, 1007, 1008, 1009, 1010, 1011, 1012, 1013, 1014, 1015, 1016, 1017, 1018, 1019, 1020, 1021, 1022, 1023]}
targets: [chair, sofa, table, bed, toilet, door]
perception: [rgbd_fusion, depth_only, ulr_only]
planners: [rrtconnect]
exploration: frontier
plan_seed: 0
min_confidence: 0.0
style: classic
models: assets/models/classic
