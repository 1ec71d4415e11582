study: trpo_norm
run_root: runs_reduced
results_root: null
seed: 3
steps: 1000000
threads: 1
device: cpu
progress: null
eval:
  every: 50000
  episodes: 10
checkpoint:
  every: 50000
log:
  train_every: 0
  tensorboard: false
  wandb: false
  progress_fraction: 0.05
  progress_minutes: 10.0
init:
  name: default
  policy_head_scale: 1.0
  value_head_scale: 1.0
normalization:
  name: obs
  clip: 10.0
  eps: 1.0e-08
adaptive:
  an:
    eps: 1.0e-08
algo:
  name: trpo
  hidden:
  - 64
  - 64
  activation: tanh
  gamma: 0.99
  lam: 0.95
  batch_size: 5000
  init_std: 1.0
  num_envs: 5
  value_lr: 0.001
  value_epochs: 80
  max_kl: 0.01
  cg_iters: 10
  cg_damping: 0.1
  backtrack_coef: 0.8
  backtrack_iters: 10
env:
  name: cartpole_swingup
sweep_info:
  section: '4.2'
  title: TRPO with normalised vs regular input states (Fig. TRPONorm)
  baseline:
    normalization: none
  reproduce: 3
