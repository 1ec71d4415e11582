# @package _global_
# budget=reduced for conf/sweep/ppo_new_details.yaml: why this budget is in docs/reproduction.md.
steps: 150000
eval:
  every: 25000
hydra:
  sweeper:
    params:
      env: cartpole_swingup,cheetah_run
      seed: range(5)
