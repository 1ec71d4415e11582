# @package _global_
# Beyond the paper: CGP (run in the paper, not reported) under LeCun, Kaiming and orthogonal initialisation.
defaults:
  - override /algo: cgp

study: cgp_init
steps: 1000000
eval:
  every: 10000
  episodes: 10
sweep_info:
  description: "Beyond the paper: CGP (run in the paper, not reported) under LeCun, Kaiming and orthogonal initialisation."
  baseline: {init: orthogonal}
hydra:
  sweeper:
    params:
      init: naive,kaiming,orthogonal
      env: cartpole_balance,cartpole_swingup,acrobot_swingup,cheetah_run,hopper_hop,walker_run
      seed: range(10)
