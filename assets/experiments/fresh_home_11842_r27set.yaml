# Round 28: the set shipped in round 27 (its full `ours`, refinements and bars; out/set_r27 holds
# a copy of assets/models at commit 1d83745, `git archive 1d83745 assets/models`) on
# fresh_home_11842.yaml's scenes, beside the shipped set.
name: fresh_home_11842_r27set
scenes: {seeds: [11842, 11843, 11844, 11845, 11846, 11847, 11848, 11849, 11850, 11851, 11852, 11853]}
targets: [chair, sofa, table, bed, toilet, door]
perception: [ours]
planners: [rrtconnect]
exploration: frontier
plan_seed: 0
models: out/set_r27
