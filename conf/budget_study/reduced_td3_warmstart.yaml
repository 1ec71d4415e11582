# @package _global_
# budget=reduced for sweeps/td3_warmstart.yaml.
# Keeps: the paper's 10,000-transition uniform-action warm start, as a small share of the run
#   (20% of 50k steps; 1% in the paper), so most of the run learns from the warmed buffer.
# Changes: 50k training steps (not 1M), 5 seeds (not 10), two tasks (not 6), an evaluation every
#   2.5k steps (21 per run).
steps: 50000
eval:
  every: 2500
hydra:
  sweeper:
    params:
      env: cartpole_swingup,cheetah_run
      seed: range(5)
      algo.warmup_steps: 0,10000
