# @package _global_
# budget=reduced for sweeps/sac_init.yaml.
# Keeps: every technique as in the paper (initialisation and normalisation act from the first
#   step; no schedule depends on the run's length); the algorithm's defaults.
# Changes: 20k training steps (not 1M: the first 2% of the paper's run, and the finals are taken there),
#   5 seeds (not 10), two tasks (not 6), an evaluation every 2k steps (11 per run).
steps: 20000
eval:
  every: 2000
hydra:
  sweeper:
    params:
      env: cartpole_swingup,cheetah_run
      seed: range(5)
