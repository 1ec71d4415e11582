# @package _global_
# SAC (Haarnoja et al. 2018) with twin critics and automatic entropy tuning. The paper
# gives no table: sizes, lr and cadence follow its TD3 table (docs/algorithms.md).
defaults:
  - override /init: orthogonal   # the paper's best scheme; its SAC code used it too

algo:
  name: sac
  hidden: [400, 300]     # actor (mean and log-std heads) and each twin critic
  activation: relu
  lr: 1.0e-3             # actor, critics and temperature
  gamma: 0.99
  tau: 5.0e-3
  buffer_size: 1000000
  batch_size: 100
  update_every: 5
  gradient_steps: 5
  learning_starts: 1000
  warmup_steps: 0
  autotune: true         # tune alpha towards entropy -|A|; false: alpha stays fixed
  alpha: 0.2             # fixed alpha, or its starting value under autotune
  init_std: 1.0          # pre-tanh std in every state at the start, under every init scheme

log:
  train_every: 1000       # off-policy updates are many and small: one train.csv row of means per 1000 env steps
checkpoint:
  every: 20000            # ~3 min of training; SIGUSR2 also checkpoints at the next episode
