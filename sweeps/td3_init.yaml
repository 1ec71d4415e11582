# @package _global_
# Paper §4.1, Fig. TD3Init: TD3 under LeCun, Kaiming and orthogonal initialisation.
defaults:
  - override /algo: td3

study: td3_init
sweep_info:          # what is said about the study (ablate_rl.config.catalog); part of no run's config
  section: "4.1"
  title: TD3 under LeCun, Kaiming and Orthogonal initialisation (Fig. TD3Init)
  baseline: {init: orthogonal}
  reproduce: 6
hydra:
  sweeper:
    params:
      init: naive,kaiming,orthogonal
      env: cartpole_balance,cartpole_swingup,acrobot_swingup,cheetah_run,hopper_hop,walker_run
      seed: range(10)
