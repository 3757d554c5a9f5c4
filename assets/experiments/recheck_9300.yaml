# A second re-check of the headline rows on scene seeds no choice and no run had used before
# (9300-9311, 1 to 4 rooms, three of each), after this round's confidence bars were chosen on
# validation 1000-1023: `ours` and the oracle, default exploration.
# `privnav run assets/experiments/recheck_9300.yaml --out out/recheck_9300 --workers 2` (about 6 min).
name: recheck_9300
scenes: {seeds: [9300, 9301, 9302, 9303, 9304, 9305, 9306, 9307, 9308, 9309, 9310, 9311]}
targets: [chair, sofa, table, bed, toilet, door]
perception: [ours, oracle]
planners: [rrtconnect]
exploration: frontier
plan_seed: 0
style: classic
models: assets/models/classic
