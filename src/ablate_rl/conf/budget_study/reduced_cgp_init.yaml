# @package _global_
# budget=reduced for conf/sweep/cgp_init.yaml: why this budget is in docs/reproduction.md.
steps: 2000
eval:
  every: 500
hydra:
  sweeper:
    params:
      env: cartpole_balance,cartpole_swingup
      seed: range(5)
