# A second, small re-check after this round's choices: ours alone, no depth noise, on scene seeds
# 10100-10103 (1 to 4 rooms), never used before. `privnav run assets/experiments/recheck_10100.yaml
# --out out/recheck_10100 --workers 2` (docs/results/recheck_10100.json).
name: recheck_10100
scenes: {seeds: [10100, 10101, 10102, 10103]}
targets: [chair, sofa, table, bed, toilet, door]
perception: [ours]
planners: [rrtconnect]
exploration: frontier
plan_seed: 0
style: classic
models: assets/models/classic
