# The round's last check: `ours` alone without noise on scene seeds 10800-10807 (1 to 4 rooms,
# two of each), which no choice and no run had used before, after merge_in_wall and
# semantic_coverage. `privnav run assets/experiments/recheck_10800.yaml --out out/recheck_10800 --workers 2`.
name: recheck_10800
scenes: {seeds: [10800, 10801, 10802, 10803, 10804, 10805, 10806, 10807]}
targets: [chair, sofa, table, bed, toilet, door]
perception: [ours]
planners: [rrtconnect]
exploration: frontier
depth_noise: [false]
plan_seed: 0
style: classic
models: assets/models/classic
