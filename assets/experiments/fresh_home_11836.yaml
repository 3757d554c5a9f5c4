# Round 27: a reviewer helper's fresh check of the shipped set (home, the defaults) on scenes no
# step had used, scored again by its own scorer (docs/results/review_r27_fresh/score.py).
name: fresh_home_11836
scenes: {seeds: [11836, 11837, 11838, 11839, 11840, 11841]}
targets: [chair, sofa, table, bed, toilet, door]
perception: [ours]
planners: [rrtconnect]
exploration: frontier
plan_seed: 0
