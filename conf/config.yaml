# ablate_rl: one run = algo x env x init x normalization x adaptive x seed.
# Every key is validated (types and ranges) before anything is built: see src/ablate_rl/run/config.py.
defaults:            # the run settings first, so an algo's config may override them (log.train_every)
  - settings          # seed, steps, eval, checkpoint, log, ...: their defaults are run/config.py's Settings (--cfg job shows them)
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
