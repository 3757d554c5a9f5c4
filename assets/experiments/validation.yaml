# The validation sweep that chooses envs.mission.MIN_CONFIDENCE: every model on validation
# scenes 1000-1007 (1 to 4 rooms, never a test scene) with no confidence bar, then
# `privnav choose-confidence out/validation/results.jsonl --out docs/results/min_confidence.json`
# (`make choose-confidence` runs both). The default exploration (frontiers from a sampled
# start, no ground truth), as the navigation tables; the oracle shows what exploration and
# grounding alone miss.
name: validation
scenes: {seeds: [1000, 1001, 1002, 1003, 1004, 1005, 1006, 1007]}
targets: [chair, sofa, table, bed, toilet, door]
perception: [oracle, ours, rgbd_fusion, depth_only, ulr_only]
planners: [rrtconnect]
exploration: frontier
plan_seed: 0
min_confidence: 0.0
