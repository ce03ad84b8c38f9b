"""The simulated users of thesis §9.8, one per walker of a batch of groups.

Forward, every user is a proportional controller to their own speed (1 m/s in the
thesis): ``a_user = speed_gain (v_d - v)``, clipped to ``[0, max_accel]`` (a person
behind a rollator pushes it, §9.2.1). Steering, while they hold it:

* ``"uncooperative"``: ``omega_user = 0``, pushing straight on even towards a wall (the
  very precautionary user of §9.8, people with modest cognitive abilities or serious
  visual impairments);
* ``"cooperative"``: turns towards the reference heading ``h_U`` the tablet shows,
  ``omega_user = steer_gain wrap(theta_U - theta)``, saturated at ``max_turn_rate``
  (the user who reduces the attitude error (9.8)).

They read the cue ``heading_ref`` (the angle of ``h_U``) of the last command.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..contract import Observation
from ..geometry.angles import wrap_angle
from ..kernels import kernel
from ..models.acceleration import AccelIntent
from .params import GroupUserParams

FloatArray = NDArray[np.float64]

#: ``[[walkers]] user``: the user models of §9.8.
GROUP_USERS = ("cooperative", "uncooperative")


class GroupUsers:
    """The users of a batch: ``models[i]`` in :data:`GROUP_USERS` and the speed
    ``speeds[i]`` [m/s] each keeps (per walker, tiled over stacked groups)."""

    def __init__(self, models: Sequence[str], speeds: ArrayLike, params: GroupUserParams | None = None) -> None:
        models = list(models)
        bad = [m for m in models if m not in GROUP_USERS]
        if bad:
            raise ValueError(f"user: expected one of {list(GROUP_USERS)}, got {bad[0]!r}")
        v = np.broadcast_to(np.asarray(speeds, dtype=float), (len(models),)).copy()
        if not (np.all(np.isfinite(v)) and np.all(v >= 0.0)):
            raise ValueError("speed_mps: expected finite speeds >= 0")
        self.models = tuple(models)
        self.cooperative = np.array([m == "cooperative" for m in models])
        self._cooperative = self.cooperative.astype(float)
        self.speeds = v
        self.params = params or GroupUserParams()

    def tiled(self, groups: int) -> GroupUsers:
        """The same users for ``groups`` stacked copies of the group."""
        return GroupUsers(self.models * groups, np.tile(self.speeds, groups), self.params)

    def step(self, observation: Observation, cues: Mapping[str, FloatArray]) -> AccelIntent:
        p = self.params
        v = np.ascontiguousarray(observation.v, dtype=float)
        theta = np.ascontiguousarray(observation.theta, dtype=float)
        ref = cues.get("heading_ref")
        ref = theta if ref is None else np.ascontiguousarray(ref, dtype=float)
        out = users_step(v, theta, ref, self.speeds, self._cooperative, p.speed_gain, p.max_accel, p.steer_gain,
                         p.max_turn_rate)
        return AccelIntent(a=out[0], omega=out[1])


def users_step_reference(v: FloatArray, theta: FloatArray, heading_ref: FloatArray, speeds: FloatArray,
                         cooperative: FloatArray, speed_gain: float, max_accel: float, steer_gain: float,
                         max_turn_rate: float) -> FloatArray:
    """Rows ``a_user, omega_user`` (module docstring); non-finite readings give 0."""
    a = np.clip(speed_gain * (speeds - np.where(np.isfinite(v), v, 0.0)), 0.0, max_accel)
    turn = np.clip(steer_gain * wrap_angle(heading_ref - theta), -max_turn_rate, max_turn_rate)
    omega = np.where((cooperative > 0.5) & np.isfinite(turn), turn, 0.0)
    return np.stack([a, omega])


def _example() -> tuple[object, ...]:
    v = np.array([0.0, 0.5, 1.2, np.nan, 0.9, 1.0])
    theta = np.array([0.0, 3.0, -3.0, 0.2, np.nan, 1.0])
    ref = np.array([0.3, -3.0, 3.0, 2.0, 0.0, 1.0 + 2.5])
    return (v, theta, ref, np.ones(6), np.array([1.0, 1.0, 0.0, 1.0, 1.0, 1.0]), 1.0, 0.5, 1.5, 1.0)


@kernel("group.users_step", users_step_reference, example=_example)
def users_step(v: FloatArray, theta: FloatArray, heading_ref: FloatArray, speeds: FloatArray,
               cooperative: FloatArray, speed_gain: float, max_accel: float, steer_gain: float,
               max_turn_rate: float) -> FloatArray:
    n = len(v)
    out = np.empty((2, n))
    two_pi = 2.0 * math.pi
    below = np.nextafter(two_pi, 0.0)
    for j in range(n):
        vj = v[j] if math.isfinite(v[j]) else 0.0
        out[0, j] = min(max(speed_gain * (speeds[j] - vj), 0.0), max_accel)
        w = 0.0
        d = heading_ref[j] - theta[j]
        if cooperative[j] > 0.5 and math.isfinite(d):
            wrapped = math.pi - min((math.pi - d) % two_pi, below)
            w = min(max(steer_gain * wrapped, -max_turn_rate), max_turn_rate)
        out[1, j] = w
    return out
