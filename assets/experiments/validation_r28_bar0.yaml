# The home separable `ours` candidate of round 28 (out/cand_r28: `make models`' command with
# `--model ours --separable`, its 3D refinements retrained on its lifted home maps; commands in
# docs/results/validation_r28.json) on home validation scenes 1000-1023 with no confidence bar
# and no second look (which reads the set's bars, still to be chosen): pass one of its bars,
# `privnav choose-confidence out/val_r28_bar0/results.jsonl --out out/cand_r28/min_confidence.json`,
# as round 27's classic candidate had them; pass two is validation_r28_bar0_look.yaml.
name: val_r28_bar0
scenes: {seeds: [1000, 1001, 1002, 1003, 1004, 1005, 1006, 1007, 1008, 1009, 1010, 1011, 1012, 1013, 1014, 1015, 1016, 1017, 1018, 1019, 1020, 1021, 1022, 1023]}
targets: [chair, sofa, table, bed, toilet, door]
perception: [ours]
planners: [rrtconnect]
exploration: frontier
plan_seed: 0
min_confidence: 0.0
second_look: null
models: out/cand_r28
style: home
