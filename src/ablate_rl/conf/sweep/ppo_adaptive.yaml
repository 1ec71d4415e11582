# @package _global_
# Paper §4.3, Figs. adaptive0/adaptive1KL: vanilla PPO, +LRS, +AN, +LRS+AN.
defaults:
  - override /algo: ppo

study: ppo_adaptive
steps: 1000000
eval:
  every: 10000
  episodes: 10
sweep_info:
  description: "Paper §4.3, Figs. adaptive0/adaptive1KL: vanilla PPO, +LRS, +AN, +LRS+AN."
  baseline: {adaptive: none}
hydra:
  sweeper:
    params:
      adaptive: "[],[lrs],[an],[lrs,an]"
      env: cartpole_balance,cartpole_swingup,acrobot_swingup,cheetah_run,hopper_hop,walker_run
      seed: range(10)
