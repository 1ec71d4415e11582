"""Rewards and observations of dm_control tasks, the same floats as dm_control's, computed faster.

dm_control computes rewards through ``rewards.tolerance`` (argument checks, ``np.logical_and``,
``np.where`` and a sigmoid per term) and reads the state by named indexing. On cartpole that
takes more of a training step than the simulator itself. ``install`` replaces the task's
``get_reward`` and ``get_observation`` on one env's task instance with the operations they
reduce to, in the same order and on the same types, so every reward and observation is
bit-identical (tests/test_fast_tasks.py checks this on every step of many episodes against the
class's own methods): the six tasks of the paper (cartpole balance and swingup with one pole and
the smooth reward, acrobot swingup, cheetah run, hopper hop, walker run) and walker's stand and
walk. Other tasks are left as they are.

Where dm_control computes on a numpy scalar, so does this module (a numpy scalar's ``**`` is C's
``pow``, an array's is a multiply, and the two differ in the last bit); where it computes on an
array, so does this module.
"""

from __future__ import annotations

import collections
from collections.abc import Callable
from typing import Any

import numpy as np

Sigmoid = Callable[[np.float64], Any]


def _sigmoid(kind: str, value_at_1: float) -> Sigmoid:
    """dm_control's ``rewards._sigmoids(x, value_at_1, kind)``, its scale computed once as it does."""
    if kind == "gaussian":
        scale = np.sqrt(-2 * np.log(value_at_1))
        return lambda x: np.exp(-0.5 * (x * scale) ** 2)
    if kind == "linear":
        scale = 1 - value_at_1

        def linear(x):
            scaled_x = x * scale
            return 1 - scaled_x if abs(scaled_x) < 1 else 0.0

        return linear
    raise ValueError(f"no exact copy of dm_control's {kind!r} sigmoid here")


class Tolerance:
    """``rewards.tolerance(x, bounds, margin, sigmoid, value_at_margin)`` for a numpy scalar ``x``
    (returns a float, as dm_control does for a scalar)."""

    def __init__(self, bounds=(0.0, 0.0), margin=0.0, sigmoid="gaussian", value_at_margin=0.1):
        self.lower, self.upper = bounds
        self.margin = margin
        self.sigmoid = _sigmoid(sigmoid, value_at_margin) if margin else None

    def __call__(self, x) -> float:  # a numpy scalar
        lower, upper = self.lower, self.upper
        if lower <= x <= upper:
            return 1.0
        if self.sigmoid is None:
            return 0.0
        d = (lower - x if x < lower else x - upper) / self.margin
        return float(self.sigmoid(d))


_GAUSSIAN_SCALE = np.sqrt(-2 * np.log(0.1))  # at dm_control's default value_at_margin


def _gaussian_array(x: np.ndarray, margin: float) -> np.ndarray:
    """``rewards.tolerance(x, margin=margin)`` (bounds (0, 0), gaussian) for an array ``x``
    (an array's ``**2`` is a multiply)."""
    d = np.where(x < 0, 0 - x, x - 0) / margin
    return np.where(x == 0, 1.0, np.exp(-0.5 * (d * _GAUSSIAN_SCALE) ** 2))


class Kernel:
    """Reads ``physics.data`` through views made once, remade if the physics reloads its data."""

    def __init__(self, physics):
        self.model = physics.model
        self._views(physics)

    def _views(self, physics) -> None:
        self.data = physics.data
        d = self.data
        self.qpos, self.qvel, self.ctrl, self.xmat = d.qpos, d.qvel, d.ctrl, d.xmat
        self.xpos, self.xipos, self.site_xpos, self.sensordata = d.xpos, d.xipos, d.site_xpos, d.sensordata

    def get_reward(self, physics):
        raise NotImplementedError

    def fresh(self, physics) -> Kernel:
        if physics.data is not self.data:
            self._views(physics)
        return self

    def body(self, name: str) -> int:
        return int(self.model.name2id(name, "body"))

    def sensor(self, name: str) -> int:
        return int(self.model.sensor_adr[self.model.name2id(name, "sensor")])


#: xmat's row-major columns (xx xy xz yx yy yz zx zy zz)
XX, XZ, ZZ = 0, 2, 8


class Cartpole(Kernel):
    """``cartpole.Balance`` with one pole and the smooth reward (balance and swingup)."""

    CENTERED = Tolerance(margin=2)

    def __init__(self, physics):
        super().__init__(physics)
        self.slider = int(self.model.jnt_qposadr[self.model.name2id("slider", "joint")])  # named qpos['slider']
        self.pole = 2  # xmat[2:] in cartpole.Physics: the bodies after the world and the cart

    def get_reward(self, physics) -> np.float64:
        k = self.fresh(physics)
        upright = (k.xmat[self.pole, ZZ] + 1) / 2
        centered = (1 + self.CENTERED(k.qpos[self.slider])) / 2
        c = float(k.ctrl[0])  # quadratic sigmoid, value 0 at margin 1: scale 1, on a 1-element array
        d = 0 - c if c < 0 else c - 0
        small_control = (4 + (1.0 if c == 0 else (1 - d * d if abs(d) < 1 else 0.0))) / 5
        small_velocity = (1 + _gaussian_array(k.qvel[1:], 5).min()) / 2
        return upright * small_control * small_velocity * centered

    def get_observation(self, physics) -> collections.OrderedDict:
        k = self.fresh(physics)
        row = k.xmat[self.pole]
        obs = collections.OrderedDict()
        obs["position"] = np.array([k.qpos[self.slider], row[ZZ], row[XZ]])
        obs["velocity"] = k.qvel.copy()
        return obs


class AcrobotSwingup(Kernel):
    """``acrobot.Balance`` with the smooth reward: the tip's distance to the target."""

    def __init__(self, physics):
        super().__init__(physics)
        self.arms = [self.body("upper_arm"), self.body("lower_arm")]
        self.target, self.tip = (int(self.model.name2id(s, "site")) for s in ("target", "tip"))

    def get_reward(self, physics) -> float:
        k = self.fresh(physics)
        to_target = np.linalg.norm(k.site_xpos[self.target] - k.site_xpos[self.tip])
        return Tolerance(bounds=(0, self.model.site_size[self.target, 0]), margin=1)(to_target)

    def get_observation(self, physics) -> collections.OrderedDict:
        k = self.fresh(physics)
        obs = collections.OrderedDict()
        obs["orientations"] = np.concatenate((k.xmat[self.arms, XZ], k.xmat[self.arms, ZZ]))
        obs["velocity"] = k.qvel.copy()
        return obs


class CheetahRun(Kernel):
    """``cheetah.Cheetah``: a linear ramp of the torso's forward speed up to 10 m/s."""

    RUNNING = Tolerance(bounds=(10, float("inf")), margin=10, value_at_margin=0, sigmoid="linear")

    def __init__(self, physics):
        super().__init__(physics)
        self.speed = self.sensor("torso_subtreelinvel")

    def get_reward(self, physics) -> float:
        return self.RUNNING(self.fresh(physics).sensordata[self.speed])


class HopperHop(Kernel):
    """``hopper.Hopper`` hopping: standing height times a linear ramp of forward speed."""

    STANDING = Tolerance((0.6, 2))
    HOPPING = Tolerance(bounds=(2, float("inf")), margin=2 / 2, value_at_margin=0.5, sigmoid="linear")

    def __init__(self, physics):
        super().__init__(physics)
        self.torso, self.foot = self.body("torso"), self.body("foot")
        self.speed = self.sensor("torso_subtreelinvel")
        self.touch = [self.sensor("touch_toe"), self.sensor("touch_heel")]

    def get_reward(self, physics) -> float:
        k = self.fresh(physics)
        height = k.xipos[self.torso, 2] - k.xipos[self.foot, 2]
        return self.STANDING(height) * self.HOPPING(k.sensordata[self.speed])

    def get_observation(self, physics) -> collections.OrderedDict:
        k = self.fresh(physics)
        obs = collections.OrderedDict()
        obs["position"] = k.qpos[1:].copy()
        obs["velocity"] = k.qvel.copy()
        obs["touch"] = np.log1p(k.sensordata[self.touch])
        return obs


class Walker(Kernel):
    """``walker.PlanarWalker``: standing and upright, times a linear ramp of speed when it moves."""

    STANDING = Tolerance(bounds=(1.2, float("inf")), margin=1.2 / 2)

    def __init__(self, physics, move_speed: float):
        super().__init__(physics)
        self.move_speed = move_speed
        self.moving = Tolerance(
            bounds=(move_speed, float("inf")), margin=move_speed / 2, value_at_margin=0.5, sigmoid="linear"
        )
        self.torso = self.body("torso")
        self.speed = self.sensor("torso_subtreelinvel")

    def get_reward(self, physics) -> np.float64:
        k = self.fresh(physics)
        standing = self.STANDING(k.xpos[self.torso, 2])
        upright = (1 + k.xmat[self.torso, ZZ]) / 2
        stand_reward = (3 * standing + upright) / 4
        if self.move_speed == 0:
            return stand_reward
        return stand_reward * (5 * self.moving(k.sensordata[self.speed]) + 1) / 6

    def get_observation(self, physics) -> collections.OrderedDict:
        k = self.fresh(physics)
        obs = collections.OrderedDict()
        obs["orientations"] = k.xmat[1:, [XX, XZ]].ravel()
        obs["height"] = k.xpos[self.torso, 2]
        obs["velocity"] = k.qvel.copy()
        return obs


def _kernel(task, physics) -> Kernel | None:
    """The replacement for this task instance, or None where none reproduces it."""
    from dm_control.suite import acrobot, cartpole, cheetah, hopper, walker

    kind = type(task)
    if kind is cartpole.Balance and not task._sparse and physics.model.njnt == 2 and physics.model.nu == 1:
        return Cartpole(physics)
    if kind is acrobot.Balance and not task._sparse:
        return AcrobotSwingup(physics)
    if kind is cheetah.Cheetah:
        return CheetahRun(physics)
    if kind is hopper.Hopper and task._hopping:
        return HopperHop(physics)
    if kind is walker.PlanarWalker:
        return Walker(physics, task._move_speed)
    return None


#: The dm_control domains this module knows (``install`` leaves every other one alone).
DOMAINS = {"cartpole", "acrobot", "cheetah", "hopper", "walker"}


def install(domain: str, env) -> bool:
    """Replace the task's reward and observation on this env where a kernel applies; True if so."""
    kernel = _kernel(env.task, env.physics) if domain in DOMAINS else None
    if kernel is None:
        return False
    env.task.get_reward = kernel.get_reward
    if hasattr(kernel, "get_observation"):
        env.task.get_observation = kernel.get_observation
    return True
