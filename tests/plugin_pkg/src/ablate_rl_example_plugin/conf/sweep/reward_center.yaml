# @package _global_
# PPO with LRS and AN, with and without the plugin's reward centering, on cartpole_balance.
defaults:
  - override /algo: ppo
  - override /env: cartpole_balance

study: reward_center
steps: 100000
sweep_info:
  description: PPO with and without reward centering (the example plugin)
  baseline: {adaptive: lrs+an}
hydra:
  sweeper:
    params:
      adaptive: "[lrs,an],[lrs,an,reward_center]"
      seed: range(3)
