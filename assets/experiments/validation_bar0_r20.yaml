# Validation scenes 1000-1023 (never a test scene): `ours` and the oracle with no confidence
# bar (`min_confidence: 0`), noise-free, the default exploration: the sweep round 20 chose the
# refine3d and lifted bars on, with bars of a class's own (envs.tuning):
# `privnav run assets/experiments/validation_bar0_r20.yaml --out out/val_bar0_r20 --workers 2`, then
# `privnav choose-confidence out/val_bar0_r20/results.jsonl --out docs/results/min_confidence_r20.json`
# (its refine3d and lifted entries are assets/models/min_confidence.json's).
name: validation_class_bars
scenes: {seeds: [1000, 1001, 1002, 1003, 1004, 1005, 1006, 1007, 1008, 1009, 1010, 1011, 1012, 1013, 1014, 1015, 1016, 1017, 1018, 1019, 1020, 1021, 1022, 1023]}
targets: [chair, sofa, table, bed, toilet, door]
perception: [oracle, ours]
planners: [rrtconnect]
exploration: frontier
plan_seed: 0
min_confidence: 0.0
style: classic
models: assets/models/classic
