# @package _global_
# Paper §4.1, Fig. TD3LateStart: a 10 000-transition uniform-action replay warm start, with LeCun and with orthogonal initialisation (the paper ran LeCun+warm start, LeCun and orthogonal; the fourth arm, orthogonal+warm start, goes beyond it).
defaults:
  - override /algo: td3

study: td3_warmstart
sweep_info:          # what is said about the study (ablate_rl.config.catalog); part of no run's config
  section: "4.1"
  title: TD3 with a uniform-action warm start vs LeCun and Orthogonal (Fig. TD3LateStart)
  baseline: {init: orthogonal, algo.warmup_steps: 0}
  reproduce: 10
hydra:
  sweeper:
    params:
      init: naive,orthogonal
      algo.warmup_steps: 0,10000
      env: cartpole_balance,cartpole_swingup,acrobot_swingup,cheetah_run,hopper_hop,walker_run
      seed: range(10)
