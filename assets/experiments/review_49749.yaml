# The independent reviewer's re-measure (round 21): the recheck_11500 headline rows on scene seeds
# 49749-49760 (1 + seed % 4 rooms: three scenes of each size), chosen by the reviewer at random.
# `privnav run assets/experiments/review_49749.yaml --out out/review_49749 --workers 2`.
name: review_r21
scenes: {seeds: [49749, 49750, 49751, 49752, 49753, 49754, 49755, 49756, 49757, 49758, 49759, 49760]}
targets: [chair, sofa, table, bed, toilet, door]
perception: [ours, oracle]
planners: [rrtconnect]
exploration: frontier
depth_noise: [false, true]
plan_seed: 0
style: classic
models: assets/models/classic
