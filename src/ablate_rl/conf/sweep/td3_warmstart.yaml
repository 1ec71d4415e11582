# @package _global_
# Paper §4.1, Fig. TD3LateStart: a 10 000-transition uniform-action replay warm start, with LeCun and with orthogonal initialisation (the paper ran LeCun+warm start, LeCun and orthogonal; the fourth arm, orthogonal+warm start, goes beyond it).
defaults:
  - override /algo: td3

study: td3_warmstart
steps: 1000000
eval:
  every: 10000
  episodes: 10
sweep_info:
  description: "Paper §4.1, Fig. TD3LateStart: a 10 000-transition uniform-action replay warm start, with LeCun and with orthogonal initialisation (the paper ran LeCun+warm start, LeCun and orthogonal; the fourth arm, orthogonal+warm start, goes beyond it)."
  baseline: {init: orthogonal, algo.warmup_steps: 0}
hydra:
  sweeper:
    params:
      init: naive,orthogonal
      algo.warmup_steps: 0,10000
      env: cartpole_balance,cartpole_swingup,acrobot_swingup,cheetah_run,hopper_hop,walker_run
      seed: range(10)
