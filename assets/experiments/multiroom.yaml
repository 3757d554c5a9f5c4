# README's multi-room table: eight held-out generated apartments (1 to 4 rooms), every
# perception model, the scripted survey. `make tablenav` runs it (about 20 min on 2 cores).
name: multiroom
scenes: {seeds: [2000, 2001, 2002, 2003, 2004, 2005, 2006, 2007]}
targets: [chair, sofa, table, door]
perception: [oracle, ours, rgbd_fusion, depth_only, ulr_only]
planners: [rrtconnect]
exploration: survey
plan_seed: 0
