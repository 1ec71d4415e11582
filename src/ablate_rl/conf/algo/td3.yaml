# @package _global_
# TD3, the paper's appendix table (Fujimoto et al. 2018). Choices where the table is
# ambiguous ("update steps 5", learning_starts) are documented in docs/algorithms.md.
defaults:
  - override /init: orthogonal   # the table's initialisation

algo:
  name: td3
  hidden: [400, 300]     # actor (tanh output) and each twin critic
  activation: relu
  lr: 1.0e-3             # actor and critics
  gamma: 0.99
  tau: 5.0e-3
  buffer_size: 1000000
  batch_size: 100
  update_every: 5        # env steps between update rounds ...
  gradient_steps: 5      # ... of 5 gradient steps: one per env step
  learning_starts: 1000  # env steps stored before the first update
  warmup_steps: 0        # uniform-action warm start (paper §5 tries 10000)
  exploration_noise: 0.1
  policy_noise: 0.2
  noise_clip: 0.5
  policy_delay: 2

log:
  train_every: 1000       # off-policy updates are many and small: one train.csv row of means per 1000 env steps
checkpoint:
  every: 20000            # ~3 min of training; SIGUSR2 also checkpoints at the next episode
