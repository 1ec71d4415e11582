# @package _global_
algo:
  hidden: [64, 64]
  learning_starts: 500
  cem_samples: 16
  gradient_steps: 1
