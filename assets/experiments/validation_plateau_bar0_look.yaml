# Pass two of the candidate set's bars (validation_plateau_bar0.yaml is pass one): no bar for
# grounding, the second look at pass one's bars (out/cand_plateau/min_confidence.json), so
# that `privnav choose-confidence out/val_plateau_bar0_look/results.jsonl --out
# out/cand_plateau/min_confidence.json` chooses on the maps a default mission sees.
name: val_plateau_bar0_look
scenes: {seeds: [1000, 1001, 1002, 1003, 1004, 1005, 1006, 1007, 1008, 1009, 1010, 1011, 1012, 1013, 1014, 1015, 1016, 1017, 1018, 1019, 1020, 1021, 1022, 1023]}
targets: [chair, sofa, table, bed, toilet, door]
perception: [ours]
planners: [rrtconnect]
exploration: frontier
plan_seed: 0
min_confidence: 0.0
second_look: 0.5
models: out/cand_plateau
style: classic
