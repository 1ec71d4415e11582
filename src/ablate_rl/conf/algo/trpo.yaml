# @package _global_
# TRPO, the paper's appendix table (Schulman et al. 2015; Spinning Up's value fit).
# Choices where the table is silent are documented in docs/algorithms.md.
defaults:
  - override /adaptive: [an]   # every baseline the paper cites normalises advantages

algo:
  name: trpo
  hidden: [64, 64]       # policy mean and value net, tanh
  activation: tanh
  gamma: 0.99
  lam: 0.95
  batch_size: 5000       # env steps per update, summed over num_envs
  num_envs: 5            # 5 x 1000 steps: each batch is five whole episodes
  init_std: 1.0          # state-independent std starts at the action limits' scale
  value_lr: 1.0e-3
  value_epochs: 80       # full-batch Adam steps per batch
  max_kl: 0.01           # trust region delta
  cg_iters: 10
  cg_damping: 0.1
  backtrack_coef: 0.8
  backtrack_iters: 10
