# Validation scenes 1000-1023 (never a test scene) at the shipped bars, the oracle and `ours`,
# with and without depth noise: the choice of the follower's start-contact allowance
# (`FollowerConfig.start_contact_m`, round 23), run once with it (0.1 m) and once on the code
# before it (commit 50a8664, a worktree); docs/results/validation_start_contact.json:
# `privnav run assets/experiments/validation_start_contact.yaml --out out/val_start_contact --workers 2`.
name: validation_start_contact
scenes: {seeds: [1000, 1001, 1002, 1003, 1004, 1005, 1006, 1007, 1008, 1009, 1010, 1011, 1012, 1013, 1014, 1015, 1016, 1017, 1018, 1019, 1020, 1021, 1022, 1023]}
targets: [chair, sofa, table, bed, toilet, door]
perception: [oracle, ours]
planners: [rrtconnect]
exploration: frontier
depth_noise: [false, true]
plan_seed: 0
style: classic
models: assets/models/classic
