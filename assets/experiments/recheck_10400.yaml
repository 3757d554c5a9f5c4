# A last check at the end of the round, `ours` alone without noise, on scene seeds 10400-10403
# (1 to 4 rooms), which no choice and no run had used: `privnav run
# assets/experiments/recheck_10400.yaml --out out/recheck_10400 --workers 1`.
name: recheck_10400
scenes: {seeds: [10400, 10401, 10402, 10403]}
targets: [chair, sofa, table, bed, toilet, door]
perception: [ours]
planners: [rrtconnect]
exploration: frontier
plan_seed: 0
style: classic
models: assets/models/classic
