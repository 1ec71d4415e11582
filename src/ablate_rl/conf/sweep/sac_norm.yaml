# @package _global_
# Paper §4.2 (text): SAC with and without input normalisation.
defaults:
  - override /algo: sac

study: sac_norm
steps: 1000000
eval:
  every: 10000
  episodes: 10
sweep_info:
  description: "Paper §4.2 (text): SAC with and without input normalisation."
  baseline: {normalization: none}
hydra:
  sweeper:
    params:
      normalization: none,obs
      env: cartpole_balance,cartpole_swingup,acrobot_swingup,cheetah_run,hopper_hop,walker_run
      seed: range(10)
