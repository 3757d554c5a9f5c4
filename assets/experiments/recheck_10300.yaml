# A re-check of the shipped set's headline rows on scene seeds 10300-10307 (1 to 4 rooms, two
# of each), which no choice and no run had used before, run once after the go stage's drive
# back and the explorer's known-margin gap crossing were checked on validation: `ours` and the
# oracle, with and without depth noise (read through the driver's filter), the default
# exploration. `privnav run assets/experiments/recheck_10300.yaml --out out/recheck_10300 --workers 2`.
name: recheck_10300
scenes: {seeds: [10300, 10301, 10302, 10303, 10304, 10305, 10306, 10307]}
targets: [chair, sofa, table, bed, toilet, door]
perception: [ours, oracle]
planners: [rrtconnect]
exploration: frontier
depth_noise: [false, true]
plan_seed: 0
style: classic
models: assets/models/classic
