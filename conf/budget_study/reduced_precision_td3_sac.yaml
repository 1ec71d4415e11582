# @package _global_
# budget=reduced for sweeps/precision_td3_sac.yaml: the cost issue's minimum (5 seeds, 2 tasks,
# 100k steps); why in docs/performance.md ("bfloat16").
steps: 100000
eval:
  every: 10000
hydra:
  sweeper:
    params:
      env: cartpole_swingup,cheetah_run
      seed: range(5)
