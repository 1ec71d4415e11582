# @package _global_
# Paper App. A, Fig. TRPOInit: TRPO under LeCun, Xavier and orthogonal initialisation.
defaults:
  - override /algo: trpo

study: trpo_init
steps: 1000000
eval:
  every: 10000
  episodes: 10
sweep_info:
  description: "Paper App. A, Fig. TRPOInit: TRPO under LeCun, Xavier and orthogonal initialisation."
  baseline: {init: orthogonal}
hydra:
  sweeper:
    params:
      init: naive,xavier,orthogonal
      env: cartpole_balance,cartpole_swingup,acrobot_swingup,cheetah_run,hopper_hop,walker_run
      seed: range(10)
