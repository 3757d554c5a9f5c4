# README's multi-room navigation table: twelve test apartments 6000-6011 (1 to 4 rooms, three
# of each), chosen before any tuning and used by no choice; every perception model; the
# privileged scripted survey (ground-truth stand points). `make tablenav` runs it and writes
# docs/results/multiroom.json.
name: multiroom
scenes: {seeds: [6000, 6001, 6002, 6003, 6004, 6005, 6006, 6007, 6008, 6009, 6010, 6011]}
targets: [chair, sofa, table, bed, toilet, door]
perception: [oracle, ours, rgbd_fusion, depth_only, ulr_only]
planners: [rrtconnect]
exploration: survey
plan_seed: 0
