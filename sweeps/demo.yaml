# @package _global_
# The demo study: PPO on cartpole_balance, LRS+AN with and without KL-cutoff, 3 seeds.
# Small enough to finish in a few minutes on 2 cores: `make demo`.
defaults:
  - override /algo: ppo
  - override /env: cartpole_balance

study: demo
steps: 100000
sweep_info:          # what is said about the study (ablate_rl.config.catalog); part of no run's config
  section: null   # beyond the paper
  title: "Demo: PPO LRS+AN with and without KL-cutoff"
  baseline: {adaptive: lrs+an}   # arm labels join the selected options with +
  reproduce: null   # not in the reproduction: `make demo` runs it
hydra:
  sweeper:
    params:
      adaptive: "[lrs,an],[lrs,an,kl_cutoff]"
      seed: range(3)
