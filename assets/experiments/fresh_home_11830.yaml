# A fresh check of the home set on scenes no step had used (round 26): `privnav run assets/experiments/fresh_home_11830.yaml --out out/fresh_home_r26 --workers 2`; summary in docs/results/fresh_home_11830.json.
name: fresh_home_r26
scenes: {seeds: [11830, 11831, 11832, 11833, 11834, 11835]}
targets: [chair, sofa, table, bed, toilet, door]
perception: [ours]
planners: [rrtconnect]
exploration: frontier
plan_seed: 0
style: home
