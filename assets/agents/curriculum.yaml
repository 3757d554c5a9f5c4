# The PPO curriculum of `privnav train-agent` (README, "Agents"): one-room scenes, goals
# within 3 m of the start, the agents' observation mode (160x120 uint8 depth, the 16x12 RGB as
# a vector). Training scenes 40000-43999 (the one-room ones: 1000 scenes); the held-out
# episodes are drawn from scenes 50000-50399 (`make agents`), which no run trains on.
env:
  depth_size: [160, 120]
  depth_format: uint8
  rgb_format: vector
  max_steps: 100
  max_geodesic: 3.0
  scene_repeat: 16       # episodes per drawn scene (a new scene costs a world build, ~0.3 s)
  style: classic         # the dress the committed PPO figures were trained and tested in
scenes:
  seeds: 40000-43999
  rooms: 1
n_envs: 2
algo: ppo
ppo:
  n_steps: 256           # per worker: 512 steps a rollout
  batch_size: 128
  n_epochs: 4
  learning_rate: 0.0003
  gamma: 0.99
  gae_lambda: 0.95
  ent_coef: 0.01
save_every: 50000
