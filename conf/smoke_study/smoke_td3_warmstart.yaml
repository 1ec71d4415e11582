# @package _global_
# debug=smoke for sweeps/td3_warmstart.yaml: its 10,000-transition warm start must end inside the
# run, or the warm-started arms would never update (validation refuses them): 12,288 steps.
steps: 12288
eval:
  every: 4096
