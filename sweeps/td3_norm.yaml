# @package _global_
# Paper §4.2, Fig. TD3Norm: TD3 with and without input normalisation.
defaults:
  - override /algo: td3

study: td3_norm
sweep_info:          # what is said about the study (ablate_rl.config.catalog); part of no run's config
  section: "4.2"
  title: TD3 with normalised vs regular input states (Fig. TD3Norm)
  baseline: {normalization: none}
  reproduce: 7
hydra:
  sweeper:
    params:
      normalization: none,obs
      env: cartpole_balance,cartpole_swingup,acrobot_swingup,cheetah_run,hopper_hop,walker_run
      seed: range(10)
