# Validation scene 1010 (never a test scene), bar-free as validation_bar0_r20.yaml and its
# noise twin: the one validation scene where a drive failed far from its goal in round 20's
# bar-free sweeps (the oracle's chair and table, collisions; the oracle + noise's table;
# `ours`' chair), so the only one the go stage's second drive (`go_again`, round 21) can
# change: it runs only after such a drive. Merged with those sweeps' other 23 scenes, it
# gives docs/results/validation_go_again.json:
# `privnav run assets/experiments/validation_go_again.yaml --out out/val_go_again --workers 2`.
name: validation_go_again
scenes: {seeds: [1010]}
targets: [chair, sofa, table, bed, toilet, door]
perception: [oracle, ours]
planners: [rrtconnect]
exploration: frontier
depth_noise: [false, true]
plan_seed: 0
min_confidence: 0.0
style: classic
models: assets/models/classic
