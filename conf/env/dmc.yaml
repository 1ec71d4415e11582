# Any dm_control suite task, by its <domain>_<task> name: env=dmc env.name=finger_spin
# (the names are dm_control's suite.ALL_TASKS; the six study tasks have their own files).
suite: dmc
name: ???
