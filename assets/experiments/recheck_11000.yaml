# A re-check of the shipped set's headline rows on scene seeds 11000-11011 (1 to 4 rooms, three
# of each), which no choice and no run had used before, run once after the passage rule
# (LAYOUT_VERSION 2): `ours` and the oracle, with and without depth noise, the default
# exploration.
# `privnav run assets/experiments/recheck_11000.yaml --out out/recheck_11000 --workers 2`.
name: recheck_11000
scenes: {seeds: [11000, 11001, 11002, 11003, 11004, 11005, 11006, 11007, 11008, 11009, 11010, 11011]}
targets: [chair, sofa, table, bed, toilet, door]
perception: [ours, oracle]
planners: [rrtconnect]
exploration: frontier
depth_noise: [false, true]
plan_seed: 0
style: classic
models: assets/models/classic
