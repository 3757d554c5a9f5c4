# A last headline re-check, `ours` alone without noise, on seeds 10600-10603 (1 to 4 rooms), never used
# before; run once at the round's end: `privnav run assets/experiments/recheck_10600.yaml --out out/recheck_10600 --workers 1`.
name: recheck_10600
scenes: {seeds: [10600, 10601, 10602, 10603]}
targets: [chair, sofa, table, bed, toilet, door]
perception: [ours]
planners: [rrtconnect]
exploration: frontier
plan_seed: 0
style: classic
models: assets/models/classic
