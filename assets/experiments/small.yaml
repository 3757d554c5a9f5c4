# The regression experiment: the lab mission with the oracle and the shipped perception,
# frontier exploration from a sampled start (the default).
# Its summary is assets/baselines/small.json; tests/test_runner.py runs it and regresses.
name: small
scenes: {presets: [lab]}
targets: [chair, sofa, table, door]
perception: [oracle, ours]
planners: [rrtconnect]
exploration: frontier
plan_seed: 0
