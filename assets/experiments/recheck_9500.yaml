# A third re-check of the headline rows on scenes 9500-9507, never used before (run once, at the end of the round that split chair clusters).
# A re-check of the headline table on scene seeds no choice and no run had used before
# (9200-9207, 1 to 4 rooms, two of each): `ours` and the oracle, default exploration.
# `privnav run assets/experiments/recheck.yaml --out out/recheck --workers 2` (about 5 min).
name: recheck_9500
scenes: {seeds: [9500, 9501, 9502, 9503, 9504, 9505, 9506, 9507]}
targets: [chair, sofa, table, bed, toilet, door]
perception: [ours, oracle]
planners: [rrtconnect]
exploration: frontier
plan_seed: 0
style: classic
models: assets/models/classic
