# Round 28: a fresh check of the shipped set after its `ours` became the separable network, on
# home scenes no step had used; fresh_home_11842_r27set.yaml runs the set it replaced on the same
# scenes, and docs/results/review_r27_fresh/score.py RECORDS (a scorer that shares no code with
# envs.scoring) scores both again.
name: fresh_home_11842
scenes: {seeds: [11842, 11843, 11844, 11845, 11846, 11847, 11848, 11849, 11850, 11851, 11852, 11853]}
targets: [chair, sofa, table, bed, toilet, door]
perception: [ours]
planners: [rrtconnect]
exploration: frontier
plan_seed: 0
