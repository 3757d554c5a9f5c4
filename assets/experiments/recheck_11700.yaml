# Round 22's fresh check after the success/SPL fix: the headline noise-free rows (`ours`, the
# oracle) on scene seeds 11700-11711 (1 to 4 rooms, three of each), which no choice and no run
# had used before, run once with nothing changed after:
# `privnav run assets/experiments/recheck_11700.yaml --out out/recheck_11700 --workers 2`.
name: recheck_11700
scenes: {seeds: [11700, 11701, 11702, 11703, 11704, 11705, 11706, 11707, 11708, 11709, 11710, 11711]}
targets: [chair, sofa, table, bed, toilet, door]
perception: [ours, oracle]
planners: [rrtconnect]
exploration: frontier
plan_seed: 0
style: classic
models: assets/models/classic
