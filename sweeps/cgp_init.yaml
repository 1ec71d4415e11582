# @package _global_
# Paper §4 (text): CGP under LeCun, Kaiming and orthogonal initialisation; the paper ran it and
# reported no figure.
defaults:
  - override /algo: cgp

study: cgp_init
sweep_info:          # what is said about the study (ablate_rl.config.catalog); part of no run's config
  section: "4"     # its text: "we ran experiments on SAC and CGP"; not reported
  title: CGP under LeCun, Kaiming and Orthogonal initialisation
  baseline: {init: orthogonal}
  reproduce: 11
hydra:
  sweeper:
    params:
      init: naive,kaiming,orthogonal
      env: cartpole_balance,cartpole_swingup,acrobot_swingup,cheetah_run,hopper_hop,walker_run
      seed: range(10)
