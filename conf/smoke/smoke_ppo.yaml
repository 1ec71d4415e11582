# @package _global_
algo:
  batch_size: 1024
  minibatch_size: 256
  epochs: 2
