# The validation sweep of the shipped set (`make choose-confidence`; trained on home-style
# scenes with depth noise): validation scenes 1000-1023 in the `home` style, no confidence bar,
# then `privnav choose-confidence out/validation_home/results.jsonl --out
# assets/models/min_confidence.json` chooses the set's bars (envs.mission.confidence_bars).
# rgbd_hr (HR RGB, not private) takes no part in missions. The default (frontier) exploration, with the
# default thin-margin fallback (0.04 m; the same sweep with `tight_margin: null` is
# docs/results/validation_home_no_tight.json).
name: validation_home
scenes: {seeds: [1000, 1001, 1002, 1003, 1004, 1005, 1006, 1007, 1008, 1009, 1010, 1011, 1012, 1013, 1014, 1015, 1016, 1017, 1018, 1019, 1020, 1021, 1022, 1023]}
targets: [chair, sofa, table, bed, toilet, door]
perception: [oracle, ours, rgbd_fusion, depth_only, ulr_only]
planners: [rrtconnect]
exploration: frontier
plan_seed: 0
min_confidence: 0.0
style: home
