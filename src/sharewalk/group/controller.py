"""The authority-sharing automaton of thesis §9.6 (Fig 9.8), for every walker of a
batch of groups at once.

Per walker, from the social forces at its footprint centre (:mod:`.forces`):

* **local minimum** ``lm``: ``h_per . h_tot < 0`` or ``|F_tot| < F_bar`` (§9.6.1);
* **reference heading** ``h_U = h_per`` near a local minimum, ``h_tot`` otherwise (§9.6.2);
* **misalignment** ``q`` with hysteresis (§9.6.4): set when ``h . h_U < cos Theta_2``,
  cleared when ``h . h_U >= cos Theta_1`` (``Theta_1 < Theta_2``);
* the robot **reorients** by (9.10), ``omega_robot = -kappa V^alpha sign(h_U^x h^y -
  h_U^y h^x)`` with ``V = 1 - h . h_U`` (9.8), while ``q`` (§9.6.3);
* the robot **brakes**, ``a_robot = -kappa_b v`` (9.12), while ``q`` or ``lm`` (§9.6.1).

Fig 9.8 itself is not in the text; its four modes are numbered here as §9.8.3 uses them
("mode IV" user in control, "mode III" robot in control):

====  =====  =====  ============================================================
mode  ``lm``  ``q``  who holds what
====  =====  =====  ============================================================
I     yes    yes    robot in control: reorients towards ``h_per``, brakes
II    yes    no     braking mode: the user steers, the robot brakes
III   no     yes    robot in control: reorients towards ``h_tot``, brakes
IV    no     no     user in control
====  =====  =====  ============================================================

The command's ``authority`` is 1 in modes I and III (the robot holds both inputs), 0.5
in mode II (it holds the forward motion only) and 0 in mode IV. The walker's own
navigation state lives here too: its current waypoint (the next one once within
``waypoint_radius``, §9.5.1), its centroid estimate (:mod:`.consensus`) and whether it
has arrived (within ``goal_radius`` of the last waypoint: it then leaves the group and
gets the passive command). A walker whose observation is not finite is released (the
passive command) and takes no part in the others' forces.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, replace
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..contract import Command, Observation
from ..models.geometry import WalkerGeometry
from . import consensus
from .automaton import attitude_rate, automaton  # noqa: F401  (re-exported: the automaton's functions)
from .field import ObstacleField
from .params import CohesionParams, ForceParams, GroupOptions, SocialForceParams
from .step import PARAMS, ROWS, field_arrays, social_force_step

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]

#: Mode numbers (Fig 9.8, as §9.8.3 names them).
MODE_ROBOT_MINIMUM, MODE_BRAKING, MODE_ROBOT, MODE_USER = 1, 2, 3, 4
#: Which of the metrics' three roles each mode is: the user, the robot, or braking.
MODE_ROLES = {MODE_ROBOT_MINIMUM: "robot", MODE_BRAKING: "braking", MODE_ROBOT: "robot", MODE_USER: "user"}


@dataclass(frozen=True)
class GroupControlState:
    """The automaton's and the navigation's state, (B,) arrays."""

    q: BoolArray               # misaligned: the robot steers (hysteresis of §9.6.4)
    waypoint: NDArray[np.int64]  # index of the current waypoint
    cx: FloatArray             # centroid estimate [m]
    cy: FloatArray
    px: FloatArray             # force point at the last step (for the dynamic consensus)
    py: FloatArray
    present: BoolArray         # took part at the last step
    arrived: BoolArray


class SocialForceController:
    """Strategy ``"social_force"``: the authority-sharing automaton of §9.6 for a batch
    of groups of ``group_size`` walkers (consecutive blocks of the batch axis).

    ``init(batch, observation)`` and ``step(state, observation, dt) -> (state, Command)``
    as every controller; ``arrived(state)`` says which walkers have reached the goal.
    The command's ``actuators`` are ``brake`` (1: engaged), ``brake_accel`` (``a_robot``
    [m/s^2], <= 0), ``steer`` (1: the robot imposes ``omega``) and the cue
    ``heading_ref`` (the angle of ``h_U`` [rad], the arrow of the tablet, §9.8).
    """

    actuators: tuple[str, ...] = ("brake", "brake_accel", "steer")
    cues: tuple[str, ...] = ("heading_ref",)
    imposes_omega = True
    step_metrics: tuple[str, ...] = ()
    approach_gain = None

    def __init__(self, waypoints: ArrayLike, group_size: int, *, params: SocialForceParams | None = None,
                 forces: ForceParams | None = None, cohesion: CohesionParams | None = None,
                 options: GroupOptions | None = None, field: ObstacleField | None = None,
                 geometry: WalkerGeometry | None = None) -> None:
        wp = np.asarray(waypoints, dtype=float)
        if wp.ndim != 2 or wp.shape[1] != 2 or len(wp) < 1 or not np.all(np.isfinite(wp)):
            raise ValueError(f"waypoints: expected a (K, 2) array of finite [x, y] in metres, got shape {wp.shape}")
        if int(group_size) < 1:
            raise ValueError(f"group_size: expected an integer >= 1, got {group_size!r}")
        self.waypoints = wp
        self.group_size = int(group_size)
        self.params = params or SocialForceParams()
        self.forces = forces or ForceParams()
        self.cohesion = cohesion or CohesionParams()
        self.options = options or GroupOptions()
        self.field = field
        self.geometry = geometry or WalkerGeometry()
        p, f, c, o = self.params, self.forces, self.cohesion, self.options
        values = {"footprint_offset": self.geometry.footprint_offset, "kappa_a": f.kappa_a, "u0_obs": f.u0_obs,
                  "r_obs": f.r_obs, "obstacle_range": f.obstacle_range if field is None else field.range_m,
                  "vortex": float(f.vortex), "u0_h": f.u0_h, "r_h": f.r_h, "d1": c.d1, "d2": c.d2, "f_max": c.f_max,
                  "cos_theta1": math.cos(p.theta1), "cos_theta2": math.cos(p.theta2), "kappa": p.kappa,
                  "alpha": p.alpha, "kappa_b": p.kappa_b, "force_min": p.force_min,
                  "waypoint_radius": o.waypoint_radius, "goal_radius": o.goal_radius}
        #: The scalar parameters of the compiled step (:data:`~sharewalk.group.step.PARAMS`).
        self.prm = np.array([values[name] for name in PARAMS], dtype=float)
        self._field_arrays: tuple[Any, ...] = field_arrays(field)

    @property
    def plot_thresholds(self) -> Mapping[str, float]:
        return {"Theta_1": self.params.theta1, "Theta_2": self.params.theta2}

    # ------------------------------------------------------------ helpers
    def force_point(self, x: FloatArray, y: FloatArray, theta: FloatArray) -> tuple[FloatArray, FloatArray]:
        """The footprint centre, where the forces act [m]."""
        off = self.geometry.footprint_offset
        return x + off * np.cos(theta), y + off * np.sin(theta)

    def _check_batch(self, batch: int) -> None:
        if batch < 1 or batch % self.group_size:
            raise ValueError(f"a batch of {batch} walkers is not a whole number of groups of {self.group_size}")

    def arrived(self, state: GroupControlState) -> BoolArray:
        """Walkers within ``goal_radius`` of the last waypoint."""
        return state.arrived

    def init(self, batch: int, observation: Observation | None = None) -> GroupControlState:
        self._check_batch(batch)
        z = np.zeros(batch)
        if observation is None:
            px, py, ok = z.copy(), z.copy(), np.zeros(batch, dtype=bool)
        else:
            ok = _finite(observation)
            px, py = self.force_point(np.where(ok, observation.x, 0.0), np.where(ok, observation.y, 0.0),
                                      np.where(ok, observation.theta, 0.0))
        cx, cy = consensus.exact_centroid(px, py, ok, self.group_size)
        return GroupControlState(q=np.zeros(batch, dtype=bool), waypoint=np.zeros(batch, dtype=np.int64),
                                 cx=np.where(ok, cx, px), cy=np.where(ok, cy, py), px=px, py=py, present=ok,
                                 arrived=np.zeros(batch, dtype=bool))

    # ------------------------------------------------------------ the step
    def step(self, state: GroupControlState, observation: Observation, dt: float
             ) -> tuple[GroupControlState, Command]:
        ok = _finite(observation)
        x, y, theta, v = (np.ascontiguousarray(a, dtype=float) for a in observation[1:5])
        if self.options.communication_range is None:  # the exact centroid, in the compiled step
            cx = cy = state.cx
            exact = True
        else:  # the Metropolis consensus over the communication graph
            px, py = self.force_point(np.where(ok, x, 0.0), np.where(ok, y, 0.0), np.where(ok, theta, 0.0))
            waypoint, arrived = self._navigate(state, px, py, ok)
            cx, cy = self._centroid(state, px, py, ok & ~arrived)
            exact = False
        out = social_force_step(x, y, theta, v, state.q.astype(float), state.waypoint.astype(float),
                                state.arrived.astype(float), cx, cy, self.waypoints, *self._field_arrays,
                                self.group_size, exact, self.prm)
        rows = dict(zip(ROWS, out, strict=True))
        q, present, arrived = rows["q"] > 0.5, rows["present"] > 0.5, rows["arrived"] > 0.5
        signals = {"mode": rows["mode"], "q": rows["q"], "lm": rows["lm"], "e_theta": rows["e_theta"],
                   "waypoint": rows["waypoint"], "centroid_x": rows["cx"], "centroid_y": rows["cy"],
                   "arrived": rows["arrived"]}
        signals.update({name: rows[name] for name in _FORCE_SIGNALS})
        cmd = Command(authority=rows["authority"], omega=rows["omega"],
                      actuators={"brake": rows["brake"], "brake_accel": rows["a_robot"], "steer": rows["q"],
                                 "heading_ref": rows["heading_ref"]},
                      signals=signals)
        new = replace(state, q=q, waypoint=rows["waypoint"].astype(np.int64), cx=rows["cx"], cy=rows["cy"],
                      px=rows["force_x"], py=rows["force_y"], present=present, arrived=arrived)
        return new, cmd

    def _navigate(self, state: GroupControlState, px: FloatArray, py: FloatArray, ok: BoolArray
                  ) -> tuple[NDArray[np.int64], BoolArray]:
        """The next waypoint once within ``waypoint_radius`` of the current one (§9.5.1);
        arrival within ``goal_radius`` of the last."""
        last = len(self.waypoints) - 1
        k = state.waypoint.copy()
        for _ in range(last):
            d = np.hypot(self.waypoints[k, 0] - px, self.waypoints[k, 1] - py)
            move = ok & ~state.arrived & (k < last) & (d < self.options.waypoint_radius)
            if not move.any():
                break
            k = k + move
        d_goal = np.hypot(self.waypoints[last, 0] - px, self.waypoints[last, 1] - py)
        arrived = state.arrived | (ok & (k == last) & (d_goal < self.options.goal_radius))
        return k, arrived

    def _centroid(self, state: GroupControlState, px: FloatArray, py: FloatArray, present: BoolArray
                  ) -> tuple[FloatArray, FloatArray]:
        """The exact centroid on a complete graph; otherwise the Metropolis dynamic
        consensus (:mod:`.consensus`), restarted from the own positions whenever the set
        of present walkers changes (an estimate leaving takes its share of the sum)."""
        n = self.group_size
        rng = self.options.communication_range
        adj = consensus.neighbours(px, py, present, n, rng)
        full = consensus.complete(adj, present)
        ex, ey = consensus.exact_centroid(px, py, present, n)
        if rng is None or full.all():
            return np.where(present, ex, px), np.where(present, ey, py)
        same = np.all((present == state.present).reshape(-1, n), axis=1).repeat(n)
        cx = np.where(same & present, state.cx + px - state.px, px)
        cy = np.where(same & present, state.cy + py - state.py, py)
        w = consensus.metropolis_weights(adj)
        for _ in range(self.options.consensus_iterations):
            cx, cy = consensus.consensus_round(np.where(present, cx, 0.0), np.where(present, cy, 0.0), w)
        whole = full.repeat(n)
        cx = np.where(whole, ex, cx)
        cy = np.where(whole, ey, cy)
        return np.where(present, cx, px), np.where(present, cy, py)


#: Step rows logged as signals under their own names: the forces and where they act.
_FORCE_SIGNALS = ("F_tot_x", "F_tot_y", "F_per_x", "F_per_y", "F_a_x", "F_a_y", "F_obs_x", "F_obs_y", "F_vortex_x",
                  "F_vortex_y", "F_h_x", "F_h_y", "F_c_x", "F_c_y", "obstacle_distance", "nearest_walker",
                  "force_x", "force_y")


def _finite(obs: Observation) -> BoolArray:
    return np.isfinite(obs.x) & np.isfinite(obs.y) & np.isfinite(obs.theta) & np.isfinite(obs.v)
