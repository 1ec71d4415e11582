# Local parallel workers over the joblib plugin: one process per core, one torch thread each.
defaults:
  - joblib

n_jobs: ${oc.env:ABLATE_RL_WORKERS,-1}   # -1: all cores
backend: loky
prefer: processes
