# A re-check of the shipped set's headline rows on scene seeds 9800-9807 (1 to 4 rooms, two of
# each), which no choice and no run had used before, run once after this round's changes and
# choices: `ours` and the oracle, with and without depth noise, under the default exploration.
# `privnav run assets/experiments/recheck_9800.yaml --out out/recheck_9800 --workers 2`.
name: recheck_9800
scenes: {seeds: [9800, 9801, 9802, 9803, 9804, 9805, 9806, 9807]}
targets: [chair, sofa, table, bed, toilet, door]
perception: [ours, oracle]
planners: [rrtconnect]
exploration: frontier
depth_noise: [false, true]
plan_seed: 0
style: classic
models: assets/models/classic
