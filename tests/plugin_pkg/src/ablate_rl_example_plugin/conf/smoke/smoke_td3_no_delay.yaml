# @package _global_
# debug=smoke for the plugin's algorithm (conf/smoke/smoke_<algo>.yaml, as the package's own): TD3's.
algo:
  hidden: [64, 64]
  learning_starts: 500
