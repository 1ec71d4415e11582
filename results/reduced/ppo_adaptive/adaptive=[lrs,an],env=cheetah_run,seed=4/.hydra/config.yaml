study: ppo_adaptive
run_root: runs_reduced
results_root: null
seed: 4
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
  progress_minutes: 10
init:
  name: default
  policy_head_scale: 1.0
  value_head_scale: 1.0
normalization:
  name: none
  clip: 10.0
  eps: 1.0e-08
adaptive:
  lrs:
    final_fraction: 0.0
  an:
    eps: 1.0e-08
algo:
  name: ppo
  hidden:
  - 64
  - 64
  activation: tanh
  gamma: 0.99
  lam: 0.95
  batch_size: 2048
  init_std: 1.0
  num_envs: 8
  lr: 0.0003
  minibatch_size: 64
  epochs: 10
  clip: 0.2
  ent_coef: 0.0
  weight_decay: 0.0
env:
  name: cheetah_run
sweep_info:
  section: '4.3'
  title: PPO vanilla, with LRS, AN and LRS+AN (Figs. adaptive0 and adaptive1KL)
  baseline:
    adaptive: none
  reproduce: 1
