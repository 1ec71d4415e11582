study: cgp_init
run_root: runs_reduced
seed: 0
steps: 2000
threads: 1
progress: null
eval:
  every: 500
  episodes: 10
checkpoint:
  every: 5000
log:
  train_every: 1000
  tensorboard: false
  wandb: false
init:
  name: naive
  policy_head_scale: 1.0
  value_head_scale: 1.0
normalization:
  name: none
  clip: 10.0
  eps: 1.0e-08
algo:
  name: cgp
  hidden:
  - 400
  - 300
  activation: relu
  lr: 0.001
  gamma: 0.99
  tau: 0.005
  buffer_size: 1000000
  batch_size: 100
  update_every: 5
  gradient_steps: 5
  learning_starts: 1000
  warmup_steps: 0
  precision: float32
  exploration_noise: 0.1
  cem_samples: 64
  cem_elites: 6
  cem_iters: 2
  policy_delay: 1
  cem_precision: float32
env:
  name: cartpole_swingup
sweep_info:
  description: 'Beyond the paper: CGP (run in the paper, not reported) under LeCun,
    Kaiming and orthogonal initialisation.'
  baseline:
    init: orthogonal
