# ablate_rl: one run = algo x env x init x normalization x adaptive x seed.
# Every key is validated (types and ranges) before anything is built: see src/ablate_rl/run/config.py.
defaults:            # this file's values first, so an algo's config may override them (log.train_every)
  - _self_
  - init: default
  - normalization: none
  - adaptive: []
  - algo: ppo
  - env: cartpole_balance
  - sweep: null        # a study file of sweeps/: sweep=td3_init or +sweep=td3_init
  - budget: paper      # budget=reduced: every study at a reduced budget, into runs_reduced/
  - optional budget_study: ${budget}_${sweep}   # its per-study part: conf/budget_study/
  - debug: null        # debug=smoke: same grid, tiny budget, into runs_smoke/
  - optional smoke: ${debug}_${algo}   # the per-algorithm part of debug=smoke: conf/smoke/smoke_<algo>.yaml
  - optional smoke_study: ${debug}_${sweep}   # its per-study part: conf/smoke_study/smoke_<study>.yaml
  - override hydra/job_logging: ablate

study: adhoc          # runs land in ${run_root}/${study}/<job>/
run_root: runs
results_root: null   # the results store (docs/run_contract.md); null: results/ beside run_root
seed: 0
steps: 1000000        # total env steps of training
threads: 1            # torch threads per run (many runs share the cores)
device: cpu           # networks and CGP's search: cpu; cuda (fails at build without a GPU); auto: cuda if torch sees one
progress: null        # null: a bar on interactive single runs, progress lines (log.progress_*) otherwise; true: a bar; false: neither
eval:
  every: 10000        # env steps between offline evaluations (also at 0 and at the end)
  episodes: 10        # deterministic policy, separate eval envs
checkpoint:
  every: 50000        # env steps; taken at the next episode boundary
log:
  train_every: 0      # 0: one train.csv row per update; N: mean metrics every N env steps
  tensorboard: false  # live curves in <run>/tensorboard/ (pip install -e '.[tensorboard]'); the CSVs stay the record
  wandb: false        # W&B offline run in <run>/wandb/ (pip install -e '.[wandb]'); `wandb sync` it later
  progress_fraction: 0.05  # a progress line (run.log, stderr) every 5% of steps ...
  progress_minutes: 10     # ... or every 10 minutes, whichever comes first

hydra:
  callbacks:
    study_progress:
      _target_: ablate_rl.launch.callbacks.StudyProgress
  run:
    dir: ${run_root}/${study}/${job_dir:${hydra.job.override_dirname}}
  sweep:
    dir: ${run_root}/${study}
    subdir: ${job_dir:${hydra.job.override_dirname}}
  job:
    chdir: false
    config:
      override_dirname:
        exclude_keys: [sweep, budget, study, run_root, progress, threads, debug, hydra.launcher, hydra/launcher,
                       hydra.launcher.n_jobs, hydra.launcher.partition, hydra.launcher.timeout_min,
                       hydra.sweep.dir, hydra.run.dir, log.train_every, log.tensorboard, log.wandb, results_root,
                       log.progress_fraction, log.progress_minutes]
