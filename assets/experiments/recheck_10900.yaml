# A re-check of the shipped set's headline rows on scene seeds 10900-10911 (1 to 4 rooms, three
# of each), which no choice and no run had used before, run once after the look-back and the
# goals in sight were chosen on validation: `ours` and the oracle, with and without depth noise,
# the default exploration.
# `privnav run assets/experiments/recheck_10900.yaml --out out/recheck_10900 --workers 2`.
name: recheck_10900
scenes: {seeds: [10900, 10901, 10902, 10903, 10904, 10905, 10906, 10907, 10908, 10909, 10910, 10911]}
targets: [chair, sofa, table, bed, toilet, door]
perception: [ours, oracle]
planners: [rrtconnect]
exploration: frontier
depth_noise: [false, true]
plan_seed: 0
style: classic
models: assets/models/classic
