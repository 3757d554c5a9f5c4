# Pass two of the round 28 home candidate's bars (validation_r28_bar0.yaml): the same scenes with
# no bar and the second look on (reading pass one's bars), `privnav choose-confidence
# out/val_r28_bar0_look/results.jsonl --out out/cand_r28/min_confidence.json`. Its `chosen_score`
# for `refine3d` is the decision figure (README, "Where the speed targets stand": at least the
# shipped `ours`' 0.960, the `chosen_score` in assets/models/min_confidence.json).
name: val_r28_bar0_look
scenes: {seeds: [1000, 1001, 1002, 1003, 1004, 1005, 1006, 1007, 1008, 1009, 1010, 1011, 1012, 1013, 1014, 1015, 1016, 1017, 1018, 1019, 1020, 1021, 1022, 1023]}
targets: [chair, sofa, table, bed, toilet, door]
perception: [ours]
planners: [rrtconnect]
exploration: frontier
plan_seed: 0
min_confidence: 0.0
second_look: 0.5
models: out/cand_r28
style: home
