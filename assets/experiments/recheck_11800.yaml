# Round 25's fresh check of the shipped set after its `ours` was re-run (and of this round's
# speed work, which changed no result): the headline noise-free rows (`ours`, the oracle) on
# scene seeds 11800-11823, which no choice and no run had used before, run once with nothing
# changed after: `privnav run assets/experiments/recheck_11800.yaml --out out/recheck_11800
# --workers 2`.
name: recheck_11800
scenes: {seeds: [11800, 11801, 11802, 11803, 11804, 11805, 11806, 11807, 11808, 11809, 11810, 11811, 11812, 11813, 11814, 11815, 11816, 11817, 11818, 11819, 11820, 11821, 11822, 11823]}
targets: [chair, sofa, table, bed, toilet, door]
perception: [ours, oracle]
planners: [rrtconnect]
exploration: frontier
plan_seed: 0
style: classic
models: assets/models/classic
