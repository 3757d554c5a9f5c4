# A re-check of the headline table on scene seeds no choice and no run had used before
# (9200-9207, 1 to 4 rooms, two of each): `ours` and the oracle, default exploration.
# `privnav run assets/experiments/recheck.yaml --out out/recheck --workers 2` (about 5 min).
name: recheck
scenes: {seeds: [9200, 9201, 9202, 9203, 9204, 9205, 9206, 9207]}
targets: [chair, sofa, table, bed, toilet, door]
perception: [ours, oracle]
planners: [rrtconnect]
exploration: frontier
plan_seed: 0
style: classic
models: assets/models/classic
