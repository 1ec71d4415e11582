# @package _global_
# Beyond the paper (docs/extending.md): PPO with LRS+AN and one of value-function clipping and
# reward scaling, the two details added through the technique registry.
defaults:
  - override /algo: ppo

study: ppo_new_details
sweep_info:          # what is said about the study (ablate_rl.config.catalog); part of no run's config
  section: null   # beyond the paper
  title: PPO with LRS+AN and one of value clipping, reward scaling
  baseline: {adaptive: lrs+an}
  reproduce: 13
hydra:
  sweeper:
    params:
      adaptive: "[lrs,an],[lrs,an,value_clip],[lrs,an,reward_scale]"
      env: cartpole_balance,cartpole_swingup,acrobot_swingup,cheetah_run,hopper_hop,walker_run
      seed: range(10)
