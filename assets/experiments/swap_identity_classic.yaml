# Round 27: the classic set moved to assets/models/classic (the same files); these missions of
# the classic navigation table (test 8000) must give its committed records field for field
# (docs/results/swap_identity_round27.json).
name: swap_identity_classic
scenes: {seeds: [8000]}
targets: [chair, sofa, table, bed, toilet, door]
perception: [ours, depth_only]
planners: [rrtconnect]
exploration: frontier
plan_seed: 0
style: classic
models: assets/models/classic
