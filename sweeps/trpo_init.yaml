# @package _global_
# Paper App. A, Fig. TRPOInit: TRPO under LeCun, Xavier and orthogonal initialisation.
defaults:
  - override /algo: trpo

study: trpo_init
sweep_info:          # what is said about the study (ablate_rl.config.catalog); part of no run's config
  section: "App. A"
  title: TRPO under LeCun, Xavier and Orthogonal initialisation (Fig. TRPOInit)
  baseline: {init: orthogonal}
  reproduce: 2
hydra:
  sweeper:
    params:
      init: naive,xavier,orthogonal
      env: cartpole_balance,cartpole_swingup,acrobot_swingup,cheetah_run,hopper_hop,walker_run
      seed: range(10)
