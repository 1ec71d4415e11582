# Hydra's default job logging to the console and run.log; tracebacks of failed runs go to run.log only,
# progress lines to stderr and run.log.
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
    class: ablate_rl.logger.RunLogHandler   # a full disk costs one warning line, not a traceback per record
    formatter: simple
    filename: ${hydra.runtime.output_dir}/run.log
root:
  level: INFO
  handlers: [console, file]
disable_existing_loggers: false
loggers:
  ablate_rl.trace:
    level: INFO
    handlers: [file]
    propagate: false
  ablate_rl.progress:   # progress lines of a run without a bar (ablate_rl.run.progress)
    level: INFO
    handlers: [stderr, file]
    propagate: false
