# Validation scenes 1000-1023 (never a test scene): `ours` and the oracle, with and without
# depth noise, at the shipped bars with the second look, the default exploration. Run to
# choose the known-floor fallback (nav.navmap.KNOWN_MARGIN, 0 against 0.02) after the go
# stage's drive back: docs/results/validation_gap.json.
# `privnav run assets/experiments/validation_gap.yaml --out out/val_gap --workers 2`.
name: val_gap
scenes: {seeds: [1000, 1001, 1002, 1003, 1004, 1005, 1006, 1007, 1008, 1009, 1010, 1011, 1012, 1013, 1014, 1015, 1016, 1017, 1018, 1019, 1020, 1021, 1022, 1023]}
targets: [chair, sofa, table, bed, toilet, door]
perception: [ours, oracle]
planners: [rrtconnect]
exploration: frontier
depth_noise: [false, true]
second_look: 0.5
plan_seed: 0
style: classic
models: assets/models/classic
