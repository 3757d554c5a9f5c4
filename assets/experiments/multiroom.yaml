# The classic set's multi-room navigation table (README's until round 27): twelve test apartments
# 8000-8011 (1 to 4 rooms, three of each), chosen before any tuning and used by no choice
# (validation: 1000-1023), in the `classic` style with the classic set (assets/models/classic)
# and its bars; every perception model, each with and without the sensor's depth noise; the
# default exploration (frontiers from a sampled start, no ground truth). `make
# tablenav-classic` runs it and writes docs/results/multiroom.json.
name: multiroom
scenes: {seeds: [8000, 8001, 8002, 8003, 8004, 8005, 8006, 8007, 8008, 8009, 8010, 8011]}
targets: [chair, sofa, table, bed, toilet, door]
perception: [oracle, ours, rgbd_fusion, depth_only, ulr_only]
planners: [rrtconnect]
exploration: frontier
depth_noise: [false, true]
plan_seed: 0
style: classic
models: assets/models/classic
