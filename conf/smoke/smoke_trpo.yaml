# @package _global_
algo:
  batch_size: 1000
  value_epochs: 5
