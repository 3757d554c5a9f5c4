# Validation scenes 1000-1023 (never a test scene): the three baselines with no confidence bar,
# noise-free, the default exploration: the sweep round 20 chose the fused bar on, with bars of a
# class's own (envs.tuning):
# `privnav run assets/experiments/validation_bar0_r20_baselines.yaml --out out/val_bar0_r20_baselines --workers 2`, then
# `privnav choose-confidence out/val_bar0_r20_baselines/results.jsonl --out docs/results/min_confidence_r20_fused.json`
# (its fused entry is assets/models/min_confidence.json's).
name: validation_class_bars_baselines
scenes: {seeds: [1000, 1001, 1002, 1003, 1004, 1005, 1006, 1007, 1008, 1009, 1010, 1011, 1012, 1013, 1014, 1015, 1016, 1017, 1018, 1019, 1020, 1021, 1022, 1023]}
targets: [chair, sofa, table, bed, toilet, door]
perception: [rgbd_fusion, depth_only, ulr_only]
planners: [rrtconnect]
exploration: frontier
plan_seed: 0
min_confidence: 0.0
style: classic
models: assets/models/classic
