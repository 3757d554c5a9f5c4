# A re-check of the shipped set's headline rows on scene seeds 11100-11111 (1 to 4 rooms, three
# of each), which no choice and no run had used before, run once after the passage rule
# (LAYOUT_VERSION 2) and the goals from a pocket: `ours` and the oracle, with and without depth
# noise, the default exploration.
# `privnav run assets/experiments/recheck_11100.yaml --out out/recheck_11100 --workers 2`.
name: recheck_11100
scenes: {seeds: [11100, 11101, 11102, 11103, 11104, 11105, 11106, 11107, 11108, 11109, 11110, 11111]}
targets: [chair, sofa, table, bed, toilet, door]
perception: [ours, oracle]
planners: [rrtconnect]
exploration: frontier
depth_noise: [false, true]
plan_seed: 0
style: classic
models: assets/models/classic
