"""Rewards and observations of dm_control tasks, the same floats as dm_control's, computed faster.

dm_control computes rewards through ``rewards.tolerance`` (argument checks, ``np.logical_and``,
``np.where`` and a sigmoid per term) and reads the state by named indexing. On cartpole that
takes more of a training step than the simulator itself. ``install`` replaces the task's
``get_reward`` (and, for cartpole, ``get_observation``) on one env's task instance with the
operations they reduce to, in the same order and on the same types, so every reward and
observation is bit-identical (tests/test_fast_tasks.py checks this on every step of many
episodes against the class's own methods): cartpole's balance and swingup (one pole, smooth
reward) and cheetah's run. Other tasks are left as they are.

Where dm_control computes on a numpy scalar, so does this module (a numpy scalar's ``**`` is C's
``pow``, an array's is a multiply, and the two differ in the last bit); where it computes on an
array, so does this module, or it uses the same IEEE operations on the array's one element.
"""

from __future__ import annotations

import collections

import numpy as np

#: dm_control's gaussian sigmoid scale at its default ``value_at_margin`` (0.1), computed as it does.
_GAUSSIAN = np.sqrt(-2 * np.log(0.1))


def _tolerance_at_zero_scalar(x: np.float64, margin: float) -> float:
    """``rewards.tolerance(x, margin=margin)`` (bounds (0, 0), gaussian) for a numpy scalar ``x``."""
    if x == 0:
        return 1.0
    d = (0 - x if x < 0 else x - 0) / margin
    return float(np.exp(-0.5 * (d * _GAUSSIAN) ** 2))


def _tolerance_at_zero_array(x: np.ndarray, margin: float) -> np.ndarray:
    """The same for an array ``x``, elementwise (an array's ``**2`` is a multiply)."""
    d = np.where(x < 0, 0 - x, x - 0) / margin
    return np.where(x == 0, 1.0, np.exp(-0.5 * (d * _GAUSSIAN) ** 2))


class Cartpole:
    """Balance and swingup with one pole and the smooth reward (``cartpole.Balance``)."""

    def __init__(self, physics):
        model = physics.model
        self.slider = int(model.jnt_qposadr[model.name2id("slider", "joint")])  # named qpos['slider']
        self.pole = 2  # xmat[2:] in cartpole.Physics: the bodies after the world and the cart
        self.zz, self.xz = 8, 2  # xmat's row-major columns: xx xy xz yx yy yz zx zy zz
        self._views(physics)

    def _views(self, physics) -> None:
        self.data = data = physics.data
        self.qpos, self.qvel, self.ctrl, self.xmat = data.qpos, data.qvel, data.ctrl, data.xmat

    def get_reward(self, physics) -> np.float64:
        if physics.data is not self.data:  # the physics reloaded its data: new arrays
            self._views(physics)
        upright = (self.xmat[self.pole, self.zz] + 1) / 2
        centered = (1 + _tolerance_at_zero_scalar(self.qpos[self.slider], 2)) / 2
        c = float(self.ctrl[0])  # quadratic sigmoid, value 0 at margin 1: scale 1
        d = 0 - c if c < 0 else c - 0
        small_control = (4 + (1.0 if c == 0 else (1 - d * d if abs(d) < 1 else 0.0))) / 5
        small_velocity = (1 + _tolerance_at_zero_array(self.qvel[1:], 5).min()) / 2
        return upright * small_control * small_velocity * centered

    def get_observation(self, physics) -> collections.OrderedDict:
        if physics.data is not self.data:
            self._views(physics)
        obs = collections.OrderedDict()
        row = self.xmat[self.pole]
        obs["position"] = np.array([self.qpos[self.slider], row[self.zz], row[self.xz]])
        obs["velocity"] = self.qvel.copy()
        return obs


class CheetahRun:
    """``cheetah.Cheetah``: a linear ramp of the torso's forward speed up to 10 m/s."""

    RUN_SPEED = 10  # cheetah._RUN_SPEED

    def __init__(self, physics):
        model = physics.model
        self.sensor = int(model.sensor_adr[model.name2id("torso_subtreelinvel", "sensor")])

    def get_reward(self, physics) -> float:
        x = physics.data.sensordata[self.sensor]  # a numpy scalar, as named indexing gives it
        if self.RUN_SPEED <= x <= float("inf"):
            return 1.0
        d = (self.RUN_SPEED - x) / self.RUN_SPEED  # below the bound (or NaN: then 0.0, as dm_control)
        return float(1 - d if abs(d) < 1 else 0.0)


def _cartpole(task, physics):
    from dm_control.suite import cartpole

    one_pole = physics.model.njnt == 2 and physics.model.nu == 1
    if type(task) is cartpole.Balance and not task._sparse and one_pole:
        return Cartpole(physics)
    return None


def _cheetah(task, physics):
    from dm_control.suite import cheetah

    return CheetahRun(physics) if type(task) is cheetah.Cheetah else None


#: domain -> a function of (task, physics) giving the replacement, or None where it does not apply.
KERNELS = {"cartpole": _cartpole, "cheetah": _cheetah}


def install(domain: str, env) -> bool:
    """Replace the task's reward and observation on this env where a kernel applies; True if so."""
    make = KERNELS.get(domain)
    kernel = make(env.task, env.physics) if make else None
    if kernel is None:
        return False
    env.task.get_reward = kernel.get_reward
    if hasattr(kernel, "get_observation"):
        env.task.get_observation = kernel.get_observation
    return True
