# @package _global_
# Paper §4.3, Figs. adaptive0/adaptive1KL: vanilla PPO, +LRS, +AN, +LRS+AN.
defaults:
  - override /algo: ppo

study: ppo_adaptive
sweep_info:          # what is said about the study (ablate_rl.config.catalog); part of no run's config
  section: "4.3"
  title: PPO vanilla, with LRS, AN and LRS+AN (Figs. adaptive0 and adaptive1KL)
  baseline: {adaptive: none}
  reproduce: 1
hydra:
  sweeper:
    params:
      adaptive: "[],[lrs],[an],[lrs,an]"
      env: cartpole_balance,cartpole_swingup,acrobot_swingup,cheetah_run,hopper_hop,walker_run
      seed: range(10)
