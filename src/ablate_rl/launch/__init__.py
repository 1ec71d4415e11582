"""Plan and fan out a study: the Hydra task, the planner, the designs, the launchers' callbacks, the
shared runs and the restore of finished ones."""
