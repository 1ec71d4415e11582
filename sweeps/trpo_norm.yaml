# @package _global_
# Paper §4.2, Fig. TRPONorm: TRPO with and without input normalisation.
defaults:
  - override /algo: trpo

study: trpo_norm
sweep_info:          # what is said about the study (ablate_rl.config.catalog); part of no run's config
  section: "4.2"
  title: TRPO with normalised vs regular input states (Fig. TRPONorm)
  baseline: {normalization: none}
  reproduce: 3
hydra:
  sweeper:
    params:
      normalization: none,obs
      env: cartpole_balance,cartpole_swingup,acrobot_swingup,cheetah_run,hopper_hop,walker_run
      seed: range(10)
