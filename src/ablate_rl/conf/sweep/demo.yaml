# @package _global_
# The demo study: PPO on cartpole_balance, LRS+AN with and without KL-cutoff, 3 seeds.
# Small enough to finish in a few minutes on 2 cores: `make demo`.
defaults:
  - override /algo: ppo
  - override /env: cartpole_balance

study: demo
steps: 100000
eval:
  every: 10000
  episodes: 10
sweep_info:
  description: PPO adaptive learning, demo budget
  baseline: {adaptive: lrs+an}   # arm labels join the selected options with +
hydra:
  sweeper:
    params:
      adaptive: "[lrs,an],[lrs,an,kl_cutoff]"
      seed: range(3)
