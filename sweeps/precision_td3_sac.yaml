# @package _global_
# Beyond the paper (docs/performance.md, "bfloat16"): TD3 and SAC with the hidden layers of their
# networks in float32 and in bfloat16 (algo.precision); bfloat16 becomes a default only if this
# study shows it equivalent. bfloat16 needs a CPU with native bfloat16 (AVX512-BF16 or AMX).
defaults:
  - override /algo: td3

study: precision_td3_sac
sweep_info:          # what is said about the study (ablate_rl.config.catalog); part of no run's config
  section: null   # beyond the paper
  title: TD3 and SAC with float32 and bfloat16 hidden layers
  baseline: {algo: td3, algo.precision: float32}
  reproduce: null   # not in the reproduction: it needs a CPU with native bfloat16
hydra:
  sweeper:
    params:
      algo: td3,sac
      algo.precision: float32,bfloat16
      env: cartpole_balance,cartpole_swingup,acrobot_swingup,cheetah_run,hopper_hop,walker_run
      seed: range(10)
