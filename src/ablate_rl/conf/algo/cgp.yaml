# @package _global_
# CGP (Simmons-Edler et al. 2019): CEM Q-learning with twin critics and a policy network
# that imitates CEM. The paper gives no table: TD3's sizes and cadence, CEM 64/6/2
# (docs/algorithms.md).
defaults:
  - override /init: orthogonal

algo:
  name: cgp
  hidden: [400, 300]     # policy (tanh output) and each twin critic
  activation: relu
  lr: 1.0e-3
  gamma: 0.99
  tau: 5.0e-3
  buffer_size: 1000000
  batch_size: 100
  update_every: 5
  gradient_steps: 5
  learning_starts: 1000
  warmup_steps: 0
  exploration_noise: 0.1 # added to the CEM action while training
  cem_samples: 64        # actions sampled per state and iteration
  cem_elites: 6          # top-k refit
  cem_iters: 2
  policy_delay: 1        # policy regression every gradient step
  cem_precision: float32   # the search's hidden layers; bfloat16 (ranking only) needs native bf16

log:
  train_every: 1000       # off-policy updates are many and small: one train.csv row of means per 1000 env steps
checkpoint:
  every: 5000             # a CGP env step costs ~0.1 s
