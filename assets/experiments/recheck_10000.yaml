# A re-check of the shipped set's headline rows on scene seeds 10000-10007 (1 to 4 rooms, two
# of each), which no choice and no run had used before, run once after the second look was
# chosen: `ours` and the oracle, with and without depth noise (noisy depth read through the
# driver's filter), under the default exploration, second look included.
# `privnav run assets/experiments/recheck_10000.yaml --out out/recheck_10000 --workers 2`.
name: recheck_10000
scenes: {seeds: [10000, 10001, 10002, 10003, 10004, 10005, 10006, 10007]}
targets: [chair, sofa, table, bed, toilet, door]
perception: [ours, oracle]
planners: [rrtconnect]
exploration: frontier
depth_noise: [false, true]
plan_seed: 0
style: classic
models: assets/models/classic
