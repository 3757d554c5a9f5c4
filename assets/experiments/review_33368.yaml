# The independent reviewer's re-measure (round 23): the review_49749 headline rows on scene seeds
# 33368-33379 (1 + seed % 4 rooms: three scenes of each size), drawn at random by a round-23
# reviewer (random.SystemRandom().randrange(20000, 90000) gave 33370, rounded down to a multiple of 4).
# `privnav run assets/experiments/review_33368.yaml --out out/review_33368 --workers 2`.
name: review_r23
scenes: {seeds: [33368, 33369, 33370, 33371, 33372, 33373, 33374, 33375, 33376, 33377, 33378, 33379]}
targets: [chair, sofa, table, bed, toilet, door]
perception: [ours, oracle]
planners: [rrtconnect]
exploration: frontier
depth_noise: [false, true]
plan_seed: 0
style: classic
models: assets/models/classic
