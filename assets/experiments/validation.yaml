# The validation sweep that chooses the classic set's bars: every model on validation scenes
# 1000-1023 (1 to 4 rooms, never a test scene) in the `classic` style with no confidence bar,
# then `privnav choose-confidence out/validation/results.jsonl --out
# assets/models/classic/min_confidence.json` (`make choose-confidence-classic` runs both). The default exploration (frontiers from a sampled
# start, no ground truth), as the navigation tables; the oracle shows what exploration and
# grounding alone miss.
name: validation
scenes: {seeds: [1000, 1001, 1002, 1003, 1004, 1005, 1006, 1007, 1008, 1009, 1010, 1011, 1012, 1013, 1014, 1015, 1016, 1017, 1018, 1019, 1020, 1021, 1022, 1023]}
targets: [chair, sofa, table, bed, toilet, door]
perception: [oracle, ours, rgbd_fusion, depth_only, ulr_only]
planners: [rrtconnect]
exploration: frontier
plan_seed: 0
min_confidence: 0.0
style: classic
models: assets/models/classic
