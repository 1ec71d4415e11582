hydra:
  run:
    dir: ${run_root}/${study}/${job_dir:${hydra.job.override_dirname}}
  sweep:
    dir: ${run_root}/${study}
    subdir: ${job_dir:${hydra.job.override_dirname}}
  launcher:
    _target_: hydra_plugins.hydra_joblib_launcher.joblib_launcher.JoblibLauncher
    n_jobs: ${oc.env:ABLATE_RL_WORKERS,-1}
    backend: loky
    prefer: processes
    require: null
    verbose: 0
    timeout: null
    pre_dispatch: 2*n_jobs
    batch_size: auto
    temp_folder: null
    max_nbytes: null
    mmap_mode: r
  sweeper:
    _target_: hydra._internal.core_plugins.basic_sweeper.BasicSweeper
    max_batch_size: null
    params:
      normalization: none,obs
      env: cartpole_swingup,cheetah_run
      seed: range(5)
  help:
    app_name: ${hydra.job.name}
    header: '${hydra.help.app_name} is powered by Hydra.

      '
    footer: 'Powered by Hydra (https://hydra.cc)

      Use --hydra-help to view Hydra specific help

      '
    template: '${hydra.help.header}

      == Configuration groups ==

      Compose your configuration from those groups (group=option)


      $APP_CONFIG_GROUPS


      == Config ==

      Override anything in the config (foo.bar=value)


      $CONFIG


      ${hydra.help.footer}

      '
  hydra_help:
    template: 'Hydra (${hydra.runtime.version})

      See https://hydra.cc for more info.


      == Flags ==

      $FLAGS_HELP


      == Configuration groups ==

      Compose your configuration from those groups (For example, append hydra/job_logging=disabled
      to command line)


      $HYDRA_CONFIG_GROUPS


      Use ''--cfg hydra'' to Show the Hydra config.

      '
    hydra_help: ???
  hydra_logging:
    version: 1
    formatters:
      simple:
        format: '[%(asctime)s][HYDRA] %(message)s'
    handlers:
      console:
        class: logging.StreamHandler
        formatter: simple
        stream: ext://sys.stdout
    root:
      level: INFO
      handlers:
      - console
    loggers:
      logging_example:
        level: DEBUG
    disable_existing_loggers: false
  job_logging:
    version: 1
    formatters:
      simple:
        format: '[%(asctime)s][%(name)s][%(levelname)s] - %(message)s'
    handlers:
      console:
        class: logging.StreamHandler
        formatter: simple
        stream: ext://sys.stdout
      stderr:
        class: logging.StreamHandler
        formatter: simple
        stream: ext://sys.stderr
      file:
        class: ablate_rl.logger.RunLogHandler
        formatter: simple
        filename: ${hydra.runtime.output_dir}/run.log
    root:
      level: INFO
      handlers:
      - console
      - file
    disable_existing_loggers: false
    loggers:
      ablate_rl.trace:
        level: INFO
        handlers:
        - file
        propagate: false
      ablate_rl.progress:
        level: INFO
        handlers:
        - stderr
        - file
        propagate: false
  env: {}
  mode: MULTIRUN
  searchpath: []
  callbacks:
    study_progress:
      _target_: ablate_rl.launch.callbacks.StudyProgress
  output_subdir: .hydra
  overrides:
    hydra:
    - hydra/launcher=local
    - hydra.mode=MULTIRUN
    task:
    - normalization=obs
    - env=cartpole_swingup
    - seed=3
    - sweep=trpo_norm
    - budget=reduced
  job:
    name: app
    chdir: false
    override_dirname: env=cartpole_swingup,normalization=obs,seed=3
    id: app_13
    num: 13
    config_name: config
    env_set: {}
    env_copy: []
    config:
      override_dirname:
        kv_sep: '='
        item_sep: ','
        exclude_keys:
        - sweep
        - budget
        - study
        - run_root
        - progress
        - threads
        - debug
        - hydra.launcher
        - hydra/launcher
        - hydra.launcher.n_jobs
        - hydra.launcher.partition
        - hydra.launcher.timeout_min
        - hydra.sweep.dir
        - hydra.run.dir
        - log.train_every
        - log.tensorboard
        - log.wandb
        - results_root
        - log.progress_fraction
        - log.progress_minutes
  runtime:
    version: 1.3.8
    version_base: '1.3'
    cwd: /work/repro
    config_sources:
    - path: hydra.conf
      schema: pkg
      provider: hydra
    - path: /work/repro/conf
      schema: file
      provider: main
    - path: /work/repro/sweeps
      schema: ablate-rl-sweeps
      provider: ablate_rl studies
    - path: ''
      schema: structured
      provider: schema
    output_dir: /work/repro/runs_reduced/trpo_norm/env=cartpole_swingup,normalization=obs,seed=3
    choices:
      debug: null
      budget: reduced
      sweep: trpo_norm
      env: cartpole_swingup
      algo: trpo
      normalization: obs
      init: default
      smoke_study: None_trpo_norm
      smoke: None_trpo
      budget_study: reduced_trpo_norm
      hydra/env: default
      hydra/callbacks: null
      hydra/job_logging: ablate
      hydra/hydra_logging: default
      hydra/hydra_help: default
      hydra/help: default
      hydra/sweeper: basic
      hydra/launcher: local
      hydra/output: default
  verbose: false
