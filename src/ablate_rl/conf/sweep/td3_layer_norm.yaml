# @package _global_
# Beyond the paper (docs/extending.md): TD3 with and without layer normalisation in its critics,
# a detail added through the technique registry.
defaults:
  - override /algo: td3

study: td3_layer_norm
steps: 1000000
eval:
  every: 10000
  episodes: 10
sweep_info:
  description: "Beyond the paper: TD3 with and without layer normalisation in the critics."
  baseline: {adaptive: none}
hydra:
  sweeper:
    params:
      adaptive: "[],[critic_layer_norm]"
      env: cartpole_balance,cartpole_swingup,acrobot_swingup,cheetah_run,hopper_hop,walker_run
      seed: range(10)
