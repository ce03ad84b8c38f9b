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
from collections.abc import Iterator, Mapping
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..contract import Command, Observation
from ..models.geometry import WalkerGeometry
from . import consensus
from .automaton import attitude_rate, automaton  # noqa: F401  (re-exported: the automaton's functions)
from .field import ObstacleField
from .limit_cycles import route_directions
from .params import CohesionParams, ForceParams, GroupOptions, LimitCycleParams, SocialForceParams
from .step import PARAMS, ROWS, field_arrays, social_force_step

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]

#: Mode numbers (Fig 9.8, as §9.8.3 names them).
MODE_ROBOT_MINIMUM, MODE_BRAKING, MODE_ROBOT, MODE_USER = 1, 2, 3, 4
#: Which of the metrics' three roles each mode is: the user, the robot, or braking.
MODE_ROLES = {MODE_ROBOT_MINIMUM: "robot", MODE_BRAKING: "braking", MODE_ROBOT: "robot", MODE_USER: "user"}


class GroupControlState(NamedTuple):
    """The automaton's and the navigation's state, (B,) float arrays (the compiled step's
    rows: flags are 0 or 1)."""

    q: FloatArray         # misaligned: the robot steers (hysteresis of §9.6.4)
    waypoint: FloatArray  # index of the current waypoint
    cx: FloatArray        # centroid estimate [m]
    cy: FloatArray
    px: FloatArray        # force point at the last step (for the dynamic consensus)
    py: FloatArray
    present: FloatArray   # took part at the last step
    arrived: FloatArray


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
                 geometry: WalkerGeometry | None = None, limit_cycle: LimitCycleParams | None = None) -> None:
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
        self.limit_cycle = limit_cycle or LimitCycleParams()
        p, f, c, o, lc = self.params, self.forces, self.cohesion, self.options, self.limit_cycle
        b1, b2, nu, x_c = lc.curve()
        values = {"footprint_offset": self.geometry.footprint_offset, "kappa_a": f.kappa_a, "u0_obs": f.u0_obs,
                  "r_obs": f.r_obs, "obstacle_range": f.obstacle_range if field is None else field.range_m,
                  "vortex": float(f.vortex), "u0_h": f.u0_h, "r_h": f.r_h, "d1": c.d1, "d2": c.d2, "f_max": c.f_max,
                  "cos_theta1": math.cos(p.theta1), "cos_theta2": math.cos(p.theta2), "kappa": p.kappa,
                  "alpha": p.alpha, "kappa_b": p.kappa_b, "force_min": p.force_min,
                  "waypoint_radius": o.waypoint_radius, "goal_radius": o.goal_radius,
                  "lc_enabled": float(lc.enabled), "lc_b1": b1, "lc_b2": b2, "lc_nu": nu, "lc_x_c": x_c,
                  "lc_f_max": lc.f_max, "lc_f_min": lc.f_min, "lc_gain": lc.feedback_gain, "lc_w1": lc.w1,
                  "lc_w2": lc.w2, "lc_w3": lc.w3, "lc_v_bar": lc.v_bar, "lc_theta": lc.theta, "lc_alpha0": lc.alpha0,
                  "lc_edge_band": lc.edge_band}
        #: The scalar parameters of the compiled step (:data:`~sharewalk.group.step.PARAMS`).
        self.prm = np.array([values[name] for name in PARAMS], dtype=float)
        self._field_arrays: tuple[Any, ...] = field_arrays(field)
        self._route_dirs = route_directions(wp)
        self._nobody: dict[int, FloatArray] = {}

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
        return state.arrived > 0.5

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
        return GroupControlState(q=z.copy(), waypoint=z.copy(), cx=np.where(ok, cx, px), cy=np.where(ok, cy, py),
                                 px=px, py=py, present=ok.astype(float), arrived=z.copy())

    # ------------------------------------------------------------ the step
    def step(self, state: GroupControlState, observation: Observation, dt: float
             ) -> tuple[GroupControlState, Command]:
        x, y, theta, v = _floats(observation.x), _floats(observation.y), _floats(observation.theta), \
            _floats(observation.v)
        if self.options.communication_range is None:  # the exact centroid, in the compiled step
            cx, cy, exact = state.cx, state.cy, True
        else:  # the Metropolis consensus over the communication graph
            ok = _finite(observation)
            px, py = self.force_point(np.where(ok, x, 0.0), np.where(ok, y, 0.0), np.where(ok, theta, 0.0))
            _, arrived = self._navigate(state, px, py, ok)
            cx, cy = self._centroid(state, px, py, ok & ~arrived)
            exact = False
        people = observation.people
        if people is None:
            groups = len(x) // self.group_size
            people = self._nobody.get(groups)
            if people is None:
                people = self._nobody.setdefault(groups, np.zeros((groups, 0, 4)))
        else:
            people = _people(people, len(x) // self.group_size)
        out = social_force_step(x, y, theta, v, state.q, state.waypoint, state.arrived, cx, cy, self.waypoints,
                                *self._field_arrays, self.group_size, exact, self.prm, people, self._route_dirs)
        q, _, _, waypoint, arrived, present, cx, cy, omega, brake, a_robot, authority, heading_ref = out[:13]
        cmd = Command(authority=authority, omega=omega,
                      actuators={"brake": brake, "brake_accel": a_robot, "steer": q, "heading_ref": heading_ref},
                      signals=StepSignals(out))
        return GroupControlState(q, waypoint, cx, cy, out[30], out[31], present, arrived), cmd

    def _navigate(self, state: GroupControlState, px: FloatArray, py: FloatArray, ok: BoolArray
                  ) -> tuple[NDArray[np.int64], BoolArray]:
        """The next waypoint once within ``waypoint_radius`` of the current one (§9.5.1);
        arrival within ``goal_radius`` of the last."""
        last = len(self.waypoints) - 1
        k = state.waypoint.astype(np.int64)
        done = state.arrived > 0.5
        for _ in range(last):
            d = np.hypot(self.waypoints[k, 0] - px, self.waypoints[k, 1] - py)
            move = ok & ~done & (k < last) & (d < self.options.waypoint_radius)
            if not move.any():
                break
            k = k + move
        d_goal = np.hypot(self.waypoints[last, 0] - px, self.waypoints[last, 1] - py)
        arrived = done | (ok & (k == last) & (d_goal < self.options.goal_radius))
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
        same = np.all((present == (state.present > 0.5)).reshape(-1, n), axis=1).repeat(n)
        cx = np.where(same & present, state.cx + px - state.px, px)
        cy = np.where(same & present, state.cy + py - state.py, py)
        w = consensus.metropolis_weights(adj)
        for _ in range(self.options.consensus_iterations):
            cx, cy = consensus.consensus_round(np.where(present, cx, 0.0), np.where(present, cy, 0.0), w)
        whole = full.repeat(n)
        cx = np.where(whole, ex, cx)
        cy = np.where(whole, ey, cy)
        return np.where(present, cx, px), np.where(present, cy, py)


class StepSignals(Mapping[str, FloatArray]):
    """The command's ``signals``: rows of the compiled step's output by name, read when
    asked (the step builds no dict): ``mode`` (1-4, Fig 9.8; 0 for a walker not
    present), ``q``, ``lm``, ``e_theta`` (the heading minus ``h_U``'s angle [rad]),
    ``waypoint``, ``centroid_x``, ``centroid_y``, ``arrived``, every force component
    (``F_a_x`` ... ``F_tot_y``, ``F_per_x``, ``F_per_y``), ``obstacle_distance`` and
    ``nearest_walker`` [m], and ``force_x``, ``force_y``: where the forces act."""

    __slots__ = ("_out",)
    INDEX: dict[str, int] = {"mode": 2, "q": 0, "lm": 1, "e_theta": 13, "waypoint": 3, "centroid_x": 6,
                             "centroid_y": 7, "arrived": 4, **{name: 14 + i for i, name in enumerate(ROWS[14:])}}

    def __init__(self, out: FloatArray) -> None:
        self._out = out

    @property
    def rows(self) -> FloatArray:
        """The whole ``(R, B)`` block of the step (rows by :data:`INDEX` and
        :data:`~sharewalk.group.step.ROWS`)."""
        return self._out

    def __getitem__(self, name: str) -> FloatArray:
        return self._out[self.INDEX[name]]

    def __iter__(self) -> Iterator[str]:
        return iter(self.INDEX)

    def __len__(self) -> int:
        return len(self.INDEX)


assert ROWS[:14] == ("q", "lm", "mode", "waypoint", "arrived", "present", "cx", "cy", "omega", "brake", "a_robot",
                     "authority", "heading_ref", "e_theta")


def _people(people: Any, groups: int) -> FloatArray:
    """The perceived people as a contiguous ``(G, P, 4)`` float array."""
    arr = people if (type(people) is np.ndarray and people.dtype == np.float64 and people.flags.c_contiguous) \
        else np.ascontiguousarray(people, dtype=float)
    if arr.ndim != 3 or arr.shape[0] != groups or arr.shape[2] != 4:
        raise ValueError(f"observation.people: expected a ({groups}, P, 4) array of [x, y, vx, vy] per group, "
                         f"got shape {arr.shape}")
    return arr


def _floats(a: Any) -> FloatArray:
    """A contiguous float64 array (itself when it is one already)."""
    if type(a) is np.ndarray and a.dtype == np.float64 and a.flags.c_contiguous:
        return a
    return np.ascontiguousarray(a, dtype=float)


def _finite(obs: Observation) -> BoolArray:
    return np.isfinite(obs.x) & np.isfinite(obs.y) & np.isfinite(obs.theta) & np.isfinite(obs.v)
