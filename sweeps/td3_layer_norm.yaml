# @package _global_
# Beyond the paper (docs/extending.md): TD3 with and without layer normalisation in its critics,
# a detail added through the technique registry.
defaults:
  - override /algo: td3

study: td3_layer_norm
sweep_info:          # what is said about the study (ablate_rl.config.catalog); part of no run's config
  section: null   # beyond the paper
  title: TD3 with and without layer normalisation in the critics
  baseline: {adaptive: none}
  reproduce: 12
hydra:
  sweeper:
    params:
      adaptive: "[],[critic_layer_norm]"
      env: cartpole_balance,cartpole_swingup,acrobot_swingup,cheetah_run,hopper_hop,walker_run
      seed: range(10)
