# @package _global_
algo:
  hidden: [64, 64]
  learning_starts: 500
