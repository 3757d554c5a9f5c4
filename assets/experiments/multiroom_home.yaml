# README's multi-room navigation table (`make tablenav`, docs/results/multiroom_home.json): the
# test apartments 8000-8011 of multiroom.yaml dressed in the `home` style (shared colours,
# per-scene themes, varied light), with the shipped set (trained on home-style scenes, depth
# noise in training) and the bars chosen for it on validation_home.yaml; every model of the
# set, with and without the sensor's depth noise; the default (frontier) exploration.
name: multiroom_home
scenes: {seeds: [8000, 8001, 8002, 8003, 8004, 8005, 8006, 8007, 8008, 8009, 8010, 8011]}
targets: [chair, sofa, table, bed, toilet, door]
perception: [oracle, ours, rgbd_fusion, depth_only, ulr_only]
planners: [rrtconnect]
exploration: frontier
depth_noise: [false, true]
plan_seed: 0
style: home
