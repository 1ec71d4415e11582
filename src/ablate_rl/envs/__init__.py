"""Environments: any dm_control suite task or Gymnasium continuous-control task, batched in one process."""

from ablate_rl.envs.dmc import TASKS, DMCEnv, VecEnv
from ablate_rl.envs.tasks import make_env, make_vec_env

__all__ = ["TASKS", "DMCEnv", "VecEnv", "make_env", "make_vec_env"]
