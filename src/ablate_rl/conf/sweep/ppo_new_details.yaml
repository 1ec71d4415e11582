# @package _global_
# Beyond the paper (docs/extending.md): PPO with LRS+AN and one of value-function clipping and
# reward scaling, the two details added through the technique registry.
defaults:
  - override /algo: ppo

study: ppo_new_details
steps: 1000000
eval:
  every: 10000
  episodes: 10
sweep_info:
  description: "Beyond the paper: PPO with LRS+AN and one of value clipping, reward scaling."
  baseline: {adaptive: lrs+an}
hydra:
  sweeper:
    params:
      adaptive: "[lrs,an],[lrs,an,value_clip],[lrs,an,reward_scale]"
      env: cartpole_balance,cartpole_swingup,acrobot_swingup,cheetah_run,hopper_hop,walker_run
      seed: range(10)
