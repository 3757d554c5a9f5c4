# The candidate classic set (issue 17's plateau recipe for `ours`: out/cand_plateau, made by
# the commands in docs/results/validation_plateau.json) on validation scenes 1000-1023 with no
# confidence bar, the default exploration. A new set has no bars yet, and the second look reads
# them, so its bars are chosen in two passes: this sweep with the second look off, then
# `privnav choose-confidence out/val_plateau_bar0/results.jsonl --out
# out/cand_plateau/min_confidence.json`; then validation_plateau_bar0_look.yaml (the same with
# the second look, at those bars) chooses them again.
name: val_plateau_bar0
scenes: {seeds: [1000, 1001, 1002, 1003, 1004, 1005, 1006, 1007, 1008, 1009, 1010, 1011, 1012, 1013, 1014, 1015, 1016, 1017, 1018, 1019, 1020, 1021, 1022, 1023]}
targets: [chair, sofa, table, bed, toilet, door]
perception: [ours]
planners: [rrtconnect]
exploration: frontier
plan_seed: 0
min_confidence: 0.0
second_look: null
models: out/cand_plateau
style: classic
