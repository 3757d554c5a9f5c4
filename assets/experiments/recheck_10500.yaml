# A re-check of the shipped set's headline rows on scene seeds 10500-10507 (1 to 4 rooms, two
# of each), which no choice and no run had used before, run once after the plateau `ours`, its
# bars and merge_stacked were chosen on validation: `ours` and the oracle, with and without
# depth noise, the default exploration.
# `privnav run assets/experiments/recheck_10500.yaml --out out/recheck_10500 --workers 2`.
name: recheck_10500
scenes: {seeds: [10500, 10501, 10502, 10503, 10504, 10505, 10506, 10507]}
targets: [chair, sofa, table, bed, toilet, door]
perception: [ours, oracle]
planners: [rrtconnect]
exploration: frontier
depth_noise: [false, true]
plan_seed: 0
style: classic
models: assets/models/classic
