# @package _global_
# debug=smoke: the same grid and code path with a tiny budget, into runs_smoke/ (beside runs/, so
# never mixed with real results). Algorithm-specific shrinking lives in conf/smoke/<algo>.yaml.
run_root: runs_smoke
steps: 4096
eval:
  every: 2048
  episodes: 2
checkpoint:
  every: 2000
progress: false
