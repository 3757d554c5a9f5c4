# `privnav run assets/experiments/validation_bar0_r18.yaml --out out/val_bar0_r18 --workers 2`; a check, not a choice: the shipped bars were kept.
# round 18's code, shipped set: no bar for grounding, the second look at the shipped bars, so
# that `privnav choose-confidence out/val_bar0_r18/results.jsonl --out docs/results/min_confidence_r18_check.json` re-chooses the bars on the maps
# a default mission (look-back, goals in sight, merge_in_wall) builds.
name: val_bar0_r18
scenes: {seeds: [1000, 1001, 1002, 1003, 1004, 1005, 1006, 1007, 1008, 1009, 1010, 1011, 1012, 1013, 1014, 1015, 1016, 1017, 1018, 1019, 1020, 1021, 1022, 1023]}
targets: [chair, sofa, table, bed, toilet, door]
perception: [ours, oracle]
planners: [rrtconnect]
exploration: frontier
plan_seed: 0
min_confidence: 0.0
second_look: 0.5
style: classic
models: assets/models/classic
