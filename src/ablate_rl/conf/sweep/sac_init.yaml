# @package _global_
# Paper §4.1, Fig. SACInit: SAC under LeCun, Kaiming and orthogonal initialisation.
defaults:
  - override /algo: sac

study: sac_init
steps: 1000000
eval:
  every: 10000
  episodes: 10
sweep_info:
  description: "Paper §4.1, Fig. SACInit: SAC under LeCun, Kaiming and orthogonal initialisation."
  baseline: {init: orthogonal}
hydra:
  sweeper:
    params:
      init: naive,kaiming,orthogonal
      env: cartpole_balance,cartpole_swingup,acrobot_swingup,cheetah_run,hopper_hop,walker_run
      seed: range(10)
