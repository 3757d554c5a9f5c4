# Independent review (r25 nav): fresh seeds 67933-67944 (start drawn with python secrets.randbelow).
name: review_r25_nav
scenes: {seeds: [67933, 67934, 67935, 67936, 67937, 67938, 67939, 67940, 67941, 67942, 67943, 67944]}
targets: [chair, sofa, table, bed, toilet, door]
perception: [ours, oracle]
planners: [rrtconnect]
exploration: frontier
plan_seed: 0
