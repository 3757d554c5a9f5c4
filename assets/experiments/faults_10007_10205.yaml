# The two scenes whose navigation faults this round fixed, re-run on the final code (both from
# used re-check ranges, so diagnosis, not evidence of generalisation): 10007 (the oracle cut off
# by its own bumps in a bathroom doorway) and 10205 (a 0.50 m passage the 5 cm map narrows).
# `privnav run assets/experiments/faults_10007_10205.yaml --out out/affected --workers 2`.
name: affected
scenes: {seeds: [10007, 10205]}
targets: [chair, sofa, table, bed, toilet, door]
perception: [ours, oracle]
planners: [rrtconnect]
exploration: frontier
depth_noise: [false, true]
plan_seed: 0
style: classic
models: assets/models/classic
