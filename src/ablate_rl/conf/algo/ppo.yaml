# @package _global_
# PPO, the paper's appendix table (Schulman et al. 2017). Choices where the table is
# ambiguous are documented in docs/algorithms.md (ent_coef, num_envs).
defaults:
  - override /adaptive: [lrs, an, kl_cutoff]   # the paper's recommendation

algo:
  name: ppo
  hidden: [64, 64]
  activation: tanh
  lr: 3.0e-4
  gamma: 0.99
  lam: 0.95
  batch_size: 2048       # env steps per update, summed over num_envs
  minibatch_size: 64
  epochs: 10
  clip: 0.2
  ent_coef: 0.0          # the table's 0.1 is reproducible with algo.ent_coef=0.1
  weight_decay: 0.0      # the table's alternative: 1e-4
  init_std: 1.0          # std starts at the action limits' scale
  num_envs: 8            # envs stepped in lockstep per process (batched forward)
