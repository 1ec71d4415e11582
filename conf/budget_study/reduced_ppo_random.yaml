# @package _global_
# budget=reduced for sweeps/ppo_random.yaml.
# Keeps: the paper's 1M training steps, so every schedule runs over the paper's horizon (LRS anneals
#   to zero at 1M), and the evaluation grid of the reduced PPO studies (reduced_ppo_adaptive.yaml),
#   so a configuration they share with ppo_adaptive or ppo_adaptive_extra is trained once; the
#   design's seed, so its configurations are the first 32 of the paper budget's draw.
# Changes: 32 configurations (not 64), 2 seeds (not 3), one task (not 6), an evaluation every 50k steps.
steps: 1000000
eval:
  every: 50000
design:
  configs: 32
  seeds: 2
hydra:
  sweeper:
    params:
      env: cartpole_swingup
