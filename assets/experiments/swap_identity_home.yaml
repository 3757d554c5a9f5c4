# Round 27: the shipped set moved from assets/models/home to assets/models (the same files) and
# home became the default style; these missions of the home navigation table (test 8000, 8003)
# must give its committed records field for field (docs/results/swap_identity_round27.json).
name: swap_identity_home
scenes: {seeds: [8000, 8003]}
targets: [chair, sofa, table, bed, toilet, door]
perception: [ours, oracle]
planners: [rrtconnect]
exploration: frontier
plan_seed: 0
