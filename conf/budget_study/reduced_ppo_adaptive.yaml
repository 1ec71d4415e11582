# @package _global_
# budget=reduced for sweeps/ppo_adaptive.yaml.
# Keeps: the paper's 1M training steps, so every schedule runs over the paper's horizon (LRS anneals
#   to zero at 1M) and each technique acts as it does in the paper; the algorithm's defaults.
# Changes: 5 seeds (not 10), two tasks (not 6), an evaluation every 50k steps (21 per run).
steps: 1000000
eval:
  every: 50000
hydra:
  sweeper:
    params:
      env: cartpole_swingup,cheetah_run
      seed: range(5)
