# A re-check of the shipped set's headline rows on scene seeds 9900-9907 (1 to 4 rooms, two of
# each), which no choice and no run had used before, run once after the depth filter was
# chosen: `ours` and the oracle, with and without depth noise (noisy depth read through the
# driver's filter, the default), under the default exploration.
# `privnav run assets/experiments/recheck_9900.yaml --out out/recheck_9900 --workers 2`.
name: recheck_9900
scenes: {seeds: [9900, 9901, 9902, 9903, 9904, 9905, 9906, 9907]}
targets: [chair, sofa, table, bed, toilet, door]
perception: [ours, oracle]
planners: [rrtconnect]
exploration: frontier
depth_noise: [false, true]
plan_seed: 0
style: classic
models: assets/models/classic
