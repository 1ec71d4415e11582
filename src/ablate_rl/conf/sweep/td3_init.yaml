# @package _global_
# Paper §4.1, Fig. TD3Init: TD3 under LeCun, Kaiming and orthogonal initialisation.
defaults:
  - override /algo: td3

study: td3_init
steps: 1000000
eval:
  every: 10000
  episodes: 10
sweep_info:
  description: "Paper §4.1, Fig. TD3Init: TD3 under LeCun, Kaiming and orthogonal initialisation."
  baseline: {init: orthogonal}
hydra:
  sweeper:
    params:
      init: naive,kaiming,orthogonal
      env: cartpole_balance,cartpole_swingup,acrobot_swingup,cheetah_run,hopper_hop,walker_run
      seed: range(10)
