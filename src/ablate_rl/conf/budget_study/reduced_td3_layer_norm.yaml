# @package _global_
# budget=reduced for conf/sweep/td3_layer_norm.yaml: why this budget is in docs/reproduction.md.
steps: 20000
eval:
  every: 2000
hydra:
  sweeper:
    params:
      env: cartpole_swingup,cheetah_run
      seed: range(5)
