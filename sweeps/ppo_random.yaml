# @package _global_
# Beyond the paper: a random design (docs/designs.md) over PPO's five adaptive techniques, its
# initialisation and its input normalisation. Configurations are drawn at random; each is trained on
# every task with design.seeds seeds and read by the marginal analysis (analysis report: <study>_marginal).
defaults:
  - override /algo: ppo

study: ppo_random
sweep_info:          # what is said about the study (ablate_rl.config.catalog); part of no run's config
  section: null
  title: "PPO, random design: LRS, AN, KL-cutoff, KL-stopping, gradient clipping, init and normalisation"
  reproduce: 5   # after the PPO and TRPO studies: the one-factor answers it is compared with
design: {kind: random, configs: 64, seeds: 3, seed: 0}
choices:
  init: [default, naive, xavier, kaiming, orthogonal]
  normalization: [none, obs]
  adaptive: {lrs: [off, on], an: [off, on], kl_cutoff: [off, on], kl_stop: [off, on], grad_clip: [off, on]}
hydra:
  sweeper:
    params:
      env: cartpole_balance,cartpole_swingup,acrobot_swingup,cheetah_run,hopper_hop,walker_run
