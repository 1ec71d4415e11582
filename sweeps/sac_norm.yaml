# @package _global_
# Paper §4.2 (text): SAC with and without input normalisation.
defaults:
  - override /algo: sac

study: sac_norm
sweep_info:          # what is said about the study (ablate_rl.config.catalog); part of no run's config
  section: "4.2"
  title: SAC with normalised vs regular input states (Section 4.2, text)
  baseline: {normalization: none}
  reproduce: 9
hydra:
  sweeper:
    params:
      normalization: none,obs
      env: cartpole_balance,cartpole_swingup,acrobot_swingup,cheetah_run,hopper_hop,walker_run
      seed: range(10)
