# @package _global_
# Paper §4.3, Figs. adaptive2/adaptive2KL: PPO with LRS+AN and one of KL-cutoff, KL-stopping, gradient clipping; vanilla PPO beside them (its runs are ppo_adaptive's, shared).
defaults:
  - override /algo: ppo

study: ppo_adaptive_extra
sweep_info:          # what is said about the study (ablate_rl.config.catalog); part of no run's config
  section: "4.3"
  title: PPO with LRS+AN and one more technique (Figs. adaptive2 and adaptive2KL)
  baseline: {adaptive: lrs+an}
  reproduce: 4
hydra:
  sweeper:
    params:
      adaptive: "[],[lrs,an],[lrs,an,kl_cutoff],[lrs,an,kl_stop],[lrs,an,grad_clip]"
      env: cartpole_balance,cartpole_swingup,acrobot_swingup,cheetah_run,hopper_hop,walker_run
      seed: range(10)
