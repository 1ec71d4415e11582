# @package _global_
# budget=reduced for sweeps/cgp_init.yaml.
# Keeps: every initialisation scheme as in the paper's other algorithms (they act from the first
#   step); CGP's defaults.
# Changes: 2k training steps (not 1M: CGP's CEM action search makes each step costly), 5 seeds
#   (not 10), two tasks (not 6), an evaluation every 500 steps (5 per run).
steps: 2000
eval:
  every: 500
hydra:
  sweeper:
    params:
      env: cartpole_balance,cartpole_swingup
      seed: range(5)
