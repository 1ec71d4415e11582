# A Gymnasium continuous-control task by its id: env=gym env.name=Pendulum-v1
# (pip install 'ablate_rl[gymnasium]'). Runs record it as env gym:<id>.
suite: gym
name: ???
