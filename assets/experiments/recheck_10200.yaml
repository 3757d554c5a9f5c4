# A re-check of the shipped set's headline rows on scene seeds 10200-10207 (1 to 4 rooms, two
# of each), which no choice and no run had used before, run once after the go stage's drive
# back (nav.navigate.navigate_to's came_by) was checked on validation: `ours` and the oracle,
# with and without depth noise (read through the driver's filter), the default exploration.
# `privnav run assets/experiments/recheck_10200.yaml --out out/recheck_10200 --workers 2`.
name: recheck_10200
scenes: {seeds: [10200, 10201, 10202, 10203, 10204, 10205, 10206, 10207]}
targets: [chair, sofa, table, bed, toilet, door]
perception: [ours, oracle]
planners: [rrtconnect]
exploration: frontier
depth_noise: [false, true]
plan_seed: 0
style: classic
models: assets/models/classic
