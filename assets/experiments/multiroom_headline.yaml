# The headline rows of README's multi-room table (multiroom.yaml's `ours` and oracle, with and
# without depth noise) alone: to re-run them after a change to the shipped `ours` without the
# baselines' 72 missions: `privnav run assets/experiments/multiroom_headline.yaml --out
# out/multiroom_headline --workers 2` (the mission keys are multiroom.yaml's).
name: multiroom_headline
scenes: {seeds: [8000, 8001, 8002, 8003, 8004, 8005, 8006, 8007, 8008, 8009, 8010, 8011]}
targets: [chair, sofa, table, bed, toilet, door]
perception: [oracle, ours]
planners: [rrtconnect]
exploration: frontier
depth_noise: [false, true]
plan_seed: 0
style: classic
models: assets/models/classic
