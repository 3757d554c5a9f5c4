# A re-check of both sets' headline rows on scene seeds 9600-9607 (1 to 4 rooms, two of each),
# which no choice and no run had used before: `ours` and the oracle of the shipped (classic)
# set, under the default exploration with the thin-margin fallback. The home-style set's
# rows are recheck_9600_home.yaml. `privnav run assets/experiments/recheck_9600.yaml --out
# out/recheck_9600 --workers 2`.
name: recheck_9600
scenes: {seeds: [9600, 9601, 9602, 9603, 9604, 9605, 9606, 9607]}
targets: [chair, sofa, table, bed, toilet, door]
perception: [ours, oracle]
planners: [rrtconnect]
exploration: frontier
plan_seed: 0
style: classic
models: assets/models/classic
