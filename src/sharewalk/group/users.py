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

from collections.abc import Mapping, Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..contract import Observation
from ..geometry.angles import wrap_angle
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
        self.speeds = v
        self.params = params or GroupUserParams()

    def tiled(self, groups: int) -> GroupUsers:
        """The same users for ``groups`` stacked copies of the group."""
        return GroupUsers(self.models * groups, np.tile(self.speeds, groups), self.params)

    def step(self, observation: Observation, cues: Mapping[str, FloatArray]) -> AccelIntent:
        p = self.params
        v = np.nan_to_num(observation.v)
        a = np.clip(p.speed_gain * (self.speeds - v), 0.0, p.max_accel)
        ref = cues.get("heading_ref")
        if ref is None:
            omega = np.zeros_like(v)
        else:
            turn = np.clip(p.steer_gain * wrap_angle(np.asarray(ref) - observation.theta), -p.max_turn_rate,
                           p.max_turn_rate)
            omega = np.where(self.cooperative, np.nan_to_num(turn), 0.0)
        return AccelIntent(a=a, omega=omega)
