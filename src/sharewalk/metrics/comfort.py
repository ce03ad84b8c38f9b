r"""One comfort metric for every guidance system (issue 20 item 1; thesis §10.2).

The thesis measures comfort differently per chapter (§10.2: "number of control
interventions (for braking and haptic guidance), qualitative psychological evaluation
(for braking, haptic, and simulated passivity guidance), and human-robot cooperation
index (for variable stiffness handling)") and names "a single common comfort metric
suitable for all guidance systems" as future work. This module defines one from what the
person wanted and what they got, so that it applies to brakes, bracelets, motors and
steering alike. It is a **discomfort**: 0 for a walker that does exactly what its person
intends, larger the more the robot overrides, interrupts or jolts them.

What the person wanted is the simulated user's intent at every step, ``(v_u, omega_u)``
(the speed they push with and the turning rate they steer with). For a simulated person
who responds to cues this is the intent *after* the cue they chose to follow: a cue
that is obeyed costs no mismatch and no jerk, only its onset (part 2); so a guidance that
acts through cues alone (the bracelets on a walker whose brakes stay off) has ``D = J = 0``
by construction, and its index is its cue onsets' share. On a front-steering walker a
torque user's column torque can be mapped to the turning rate the hand is trying to reach
(:func:`turn_rate_from_torque`). What they got is the walker's motion ``(v, omega)`` over
the same step. Everything is per walker, over its active steps (``T`` its active time): a
batch of N walkers gives exactly the values of N single runs.

A handle at ``(x_h, h y_h)`` from the rear-axle midpoint (``h = +1`` left, ``-1`` right)
moves, for a body velocity ``(v, omega)``, with ``u_h(v, omega) = (v - h y_h omega,
x_h omega)`` (default: above the rear wheels, ``x_h = 0``, ``y_h = b/2`` of
:class:`~sharewalk.models.geometry.WalkerGeometry`).

Parts
-----
1. **Intent mismatch** ``D`` [m/s]: the velocity difference felt at the handles,

   .. math::  D = \frac{1}{T}\int_0^T \frac{1}{2}\sum_{h=\pm 1}
              \big\| u_h(\Delta v, \Delta\omega) \big\|\, dt,
              \qquad \Delta v = v - v_u,\ \Delta\omega = \omega - \omega_u,

   (with the defaults the rear wheels' mean rim-speed mismatch). Justification: the
   thesis's passivity requirement (§4.1: the forward velocity is the user's, "to avoid
   uncomfortable situations where the robot pulls the assisted person"); simulated
   passivity's psychological evaluation (§6.7.2: the walker "well adapted to their speed
   and natural pace") is exactly ``Delta v = 0``; and the cooperation index (7.23) of
   §7.6.2 measures the effort the robot spends *against* the user, ``(\int i^2 ds /
   L)^{-1}``, whose physical counterpart at the person's hands is the motion they did not
   ask for. ``D`` is normalised by the person's own mean intended speed ``\bar v_u``
   (floored at ``min_speed``; the part ``intent_mismatch``: the share of their walking
   motion overridden).
2. **Interventions per minute** ``H`` [1/min]: the times the robot starts acting on the
   person, §5.5.1's "number of times in which the brakes or the bracelets are activated"
   (Table 5.3), extended to motors: ``handovers_per_min``, the steps at which a brake
   engages or switches wheel (a change of the logged ``act.brake`` to a non-zero value:
   exactly :class:`~sharewalk.metrics.core.DeviceCounter`'s ``braking_actions``) or the
   robot's share rises by at least ``sharp_handover`` (0.5) within one control step (a
   motor window opening, a rigid-mode switch; one count per step, rises only: giving the
   authority back is no activation, as core's ``interventions`` count rises only; not at
   the start: a robot in control from the first step hands nothing over); plus
   ``cue_onsets_per_min``, a bracelet starting or switching side (exactly core's
   ``haptic_activations``). §5.5.1-§5.5.2 relate fewer of them to the perceived comfort;
   §7.1 rejects a sharp allocation because "a sudden reorientation of the front wheels
   would stiffly happen whenever the robot takes the control". A gradual change of
   authority (variable stiffness's compliance) counts none; the total variation ``\int
   |da|`` per minute is ``authority_variation_per_min``, and the sharp falls of the share
   (by ``sharp_handover`` within a step: the robot letting go at once) are
   ``sharp_releases_per_min``, reported beside ``H``, not in it. Normalised by the person's
   reaction time ``T_r`` (0.5 s, the older adults' vibrotactile choice reaction of
   :class:`~sharewalk.users.haptic.HapticResponse`): ``H T_r`` is the share of time spent
   registering a change of who is in control or what is asked (if they did not overlap).
3. **Peak added jerk** ``J`` [m/s^3]: the largest jolt the walker's motion has *beyond*
   the person's own, over the window ``T_j`` (0.1 s; ``n = round(T_j / dt)`` steps,
   ``T = n dt``),

   .. math::  J = \max_t \max_h \frac{\big[\, \| \delta^2 u_h(v, \omega)(t) \|
              - \max_{t - T < s \le t} \| \delta^2 u_h(v_u, \omega_u)(s) \| \,\big]_+}{T^2},
              \qquad \delta^2 x(t) = x(t) - 2 x(t - T) + x(t - 2T),

   the second difference of the handle velocity the walker gives minus the largest of the
   handle velocity the person asks for within the last ``T`` (norms subtracted, then
   clipped at 0): the person's own jolt, allowing the walker to follow it up to ``T``
   late (any motion that is a positive-weight average of the intent over the last ``T``
   has ``|delta^2|`` at most that envelope, so it adds nothing). Why not the jerk of
   the mismatch ``Delta``: the simulated people's intent is rough (an Ornstein-Uhlenbeck
   drift, white-noise increments), and any walker that filters or overrides it (a steering
   column lagging the hands, a robot that sets the turning rate) would put the second
   difference of that noise into ``delta^2 Delta`` in full: a measure of the user model's
   roughness, growing as ``T_j`` shrinks, not of the robot. Here a walker that passes the
   intent through (a braked walker with its brakes off, a diff-drive with its motors off)
   scores exactly 0 however rough the intent; one that only smooths it (the plain
   front-steering column) scores about 0; a robot that jolts the motion (a brake locking
   a wheel, a motor window opening) scores the jolt: a step ``S`` of the motion on a smooth
   intent gives ``S / T^2`` (``S / (round(T_j / dt) dt)^2``: ``T`` = 0.098 s at 7 ms), a ramp
   of slope ``r`` starting gives ``r / T``, a parabola ``c t^2 / 2`` gives ``c`` (its jerk).
   Measured on the plain front-steering walker with the default people (lab route 1): the
   mismatch's jerk gives 15-29 m/s^3 (issue 20's review), the same-instant difference of
   the two jolts (no envelope) 5-13 m/s^3, halving as ``T_j`` doubles (noise), this ``J``
   0-0.5 m/s^3, and 0 for people without drift; path following's 21-53 m/s^3 stay with or
   without the drift (the robot's own jolts). By the triangle inequality ``J`` is at most
   the mismatch's jerk ``\| \delta^2 u_h(\Delta v, \Delta \omega) \| / T^2`` (equal when the
   intent is smooth); a blind spot: a robot that replaced a rough intent by an equally
   rough motion of its own would score 0. Justification: §5.1 "the reduced comfort coming from curvature discontinuity
   [14] generated by rotations around a blocked wheel", §5.3 (chattering "generates
   discomfort"), §7.1 (car-like kinematics: "superior perceived comfort"). ``T_j = 0.1 s``
   is the FriWalk's actuation delay of §5.3.2, shorter than any reaction (a person cannot
   brace for a jolt within it). Normalised as ``J T^2 / \bar v_u`` (the sharpest change of
   the motion within the window, as a share of the person's pace). ``J`` is one sample
   per run (its maximum): read the part ``jerk_share`` as "the worst jolt", not an
   average.

Combination
-----------
.. math::  C = \frac{D}{\bar v_u} + H\,T_r + \frac{J\,T^2}{\bar v_u}

(``discomfort_index``, dimensionless; its summands are ``intent_mismatch``,
``intervention_share`` and ``jerk_share``): each part turned into a share by a scale of the
person or of the hardware (their pace, their reaction time, the actuation delay), with
weight 1 each. The scales are fixed documented constants (:class:`ComfortParams`), not
fitted and never tuned to make an ordering come out; every part is reported on its own as
well, so an ordering can be checked part by part.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .._params import param, validate
from ..models.geometry import WalkerGeometry

FloatArray = NDArray[np.float64]

#: The per-walker comfort metrics (keys of :meth:`ComfortStatistics.walker_metrics`).
COMFORT_KEYS = ("intent_mismatch_mps", "intent_mismatch", "speed_mismatch_mps", "turn_mismatch_radps",
                "handovers_per_min", "cue_onsets_per_min", "interventions_per_min", "sharp_releases_per_min",
                "authority_variation_per_min",
                "peak_jerk_mps3", "intervention_share", "jerk_share", "discomfort_index",
                "mean_intended_speed_mps")
#: Units of those keys the names do not carry.
COMFORT_UNITS = {"handovers_per_min": "1/min", "cue_onsets_per_min": "1/min", "interventions_per_min": "1/min",
                 "sharp_releases_per_min": "1/min",
                 "authority_variation_per_min": "1/min", "peak_jerk_mps3": "m/s^3"}
#: The keys :func:`turn_rate_from_torque` needs in ``hand`` (the torque intent).
HAND_KEYS = ("hand_stiffness", "hand_damping", "front_distance", "max_steering")

_GEOMETRY = WalkerGeometry()


@dataclass(frozen=True, kw_only=True)
class ComfortParams:
    """Scales and thresholds of the comfort metric (module docstring)."""

    handle_forward: float = param(0.0, unit="m", symbol="x_h", source="chosen: a rollator's handles stand above "
                                  "its rear wheels", doc="handles ahead of the rear-axle midpoint", ge=-1.0, le=1.0)
    handle_half_width: float = param(_GEOMETRY.semi_axle, unit="m", symbol="y_h", source="b/2 of (2.2) "
                                     "(WalkerGeometry.semi_axle)", doc="lateral offset of each handle", ge=0.0,
                                     le=1.0)
    jerk_window: float = param(0.1, unit="s", symbol="T_j", source="§5.3.2 (the FriWalk's 100 ms actuation delay)",
                               doc="window of the added jerk's second difference", gt=0.0, le=2.0)
    sharp_handover: float = param(0.5, unit="", symbol="", source="chosen: half the authority within one step",
                                  doc="rise of the robot's share in one step that counts as a sharp hand-over",
                                  gt=0.0, le=1.0)
    reaction_time: float = param(0.5, unit="s", symbol="T_r", source="HapticResponse.reaction (older adults' "
                                 "vibrotactile choice reaction)", doc="normalisation of the interventions' rate",
                                 gt=0.0, le=5.0)
    min_speed: float = param(0.05, unit="m/s", symbol="", source="chosen",
                             doc="floor of the mean intended speed in the normalisations (a person who never "
                                 "walks)", gt=0.0, le=1.0)

    def __post_init__(self) -> None:
        validate(self)


def check_hand(hand: Mapping[str, Any]) -> dict[str, Any]:
    """``hand`` for :func:`turn_rate_from_torque`, checked: exactly :data:`HAND_KEYS`,
    finite, ``hand_stiffness > 0`` (it divides), ``hand_damping >= 0``, ``front_distance
    > 0``, ``0 < max_steering < pi/2``. ``hand_stiffness`` and ``hand_damping`` may be
    ``(B,)`` arrays (each person's grip). Raises ``ValueError`` naming the key."""
    keys = set(hand)
    if keys != set(HAND_KEYS):
        raise ValueError(f"hand: expected the keys {list(HAND_KEYS)}, got {sorted(keys)}")
    out: dict[str, Any] = {}
    for k in HAND_KEYS:
        value = np.asarray(hand[k], dtype=float)
        if not np.all(np.isfinite(value)):
            raise ValueError(f"hand.{k}: expected finite values")
        out[k] = value if value.ndim else float(value)
    if not np.all(out["hand_stiffness"] > 0.0):
        raise ValueError("hand.hand_stiffness: expected > 0 N m/rad (the inverse of the hand model divides by it)")
    if not np.all(out["hand_damping"] >= 0.0):
        raise ValueError("hand.hand_damping: expected >= 0 N m s/rad")
    if not out["front_distance"] > 0.0:
        raise ValueError("hand.front_distance: expected > 0 m")
    if not 0.0 < out["max_steering"] < math.pi / 2:
        raise ValueError("hand.max_steering: expected in (0, pi/2) rad")
    return out


def turn_rate_from_torque(v: FloatArray, phi: FloatArray, phi_rate: FloatArray, torque: FloatArray, *,
                          hand_stiffness: Any, hand_damping: Any, front_distance: float,
                          max_steering: float) -> FloatArray:
    """The turning rate [rad/s] a column torque ``torque`` [N m] is trying to reach: the
    hand model of :class:`~sharewalk.models.walkers.FrontSteeringHardware`,
    ``tau = K_h (phi_u - phi) - B_h phi_dot``, inverted for the wanted angle ``phi_u``
    (clipped to ``max_steering``), then ``omega_u = v tan(phi_u) / d`` (2.3). ``K_h`` and
    ``B_h`` are scalars or one per walker (a population's grips differ); ``K_h > 0``
    (:func:`check_hand`)."""
    phi_u = np.clip(phi + (torque + hand_damping * phi_rate) / hand_stiffness, -max_steering, max_steering)
    return v * np.tan(phi_u) / front_distance


class ComfortStatistics:
    """Running per-walker sums of the comfort metric, ``O(B)`` memory (plus the jerk
    window's ``2 n + 1`` past motions and intents and the ``n`` past intent jolts,
    ``n = round(T_j / dt)``)."""

    def __init__(self, batch: int, dt: float, params: ComfortParams | None = None) -> None:
        self.params = p = params or ComfortParams()
        self.dt = float(dt)
        self.batch = batch
        self.lag = max(1, int(round(p.jerk_window / dt)))
        z = np.zeros(batch)
        self.time = z.copy()
        self.mismatch = z.copy()
        self.speed_mismatch = z.copy()
        self.turn_mismatch = z.copy()
        self.intended_speed = z.copy()
        self.handovers = np.zeros(batch, dtype=np.int64)
        self.cue_onsets = np.zeros(batch, dtype=np.int64)
        self.releases = np.zeros(batch, dtype=np.int64)
        self.variation = z.copy()
        self.peak_jerk = z.copy()
        self.steps = np.zeros(batch, dtype=np.int64)
        self._prev_authority = z.copy()
        self._prev_cue = z.copy()
        self._prev_brake = z.copy()
        self._ring = np.zeros((2 * self.lag + 1, 4, batch))  # past (v, omega, v_u, omega_u)
        self._own = np.zeros((self.lag, 2, batch))  # the person's own |delta^2 u_h(intent)| over the last T, both hands
        self._k = 0

    def update(self, active: Any, v_user: FloatArray, omega_user: FloatArray, v: FloatArray, omega: FloatArray,
               authority: FloatArray, cue: FloatArray | None = None, brake: FloatArray | None = None) -> None:
        """One control step of every walker; ``active`` masks the walkers still running
        (a stopped walker never runs again). ``cue``: the bracelets' command (0 none, its
        sign the side); ``brake``: the brakes' command (0 released, else which wheel)."""
        p, dt = self.params, self.dt
        act = np.asarray(active, dtype=float) > 0.5
        every = bool(act.all())  # the common case (as the loop's n_active == batch): no masks
        ring = self._ring
        now = ring[self._k % len(ring)]
        now[0], now[1], now[2], now[3] = v, omega, v_user, omega_user
        np.nan_to_num(now, copy=False, nan=0.0, posinf=0.0, neginf=0.0)
        if not every:
            now *= act
        vm, wm, vu, wu = now
        dv, dw = vm - vu, wm - wu
        a = np.nan_to_num(authority)
        if not every:
            a = np.where(act, a, self._prev_authority)
        if self._k == 0:  # a robot in control from the first step hands nothing over
            self._prev_authority = a.copy()
        self.time += dt if every else act * dt
        self.intended_speed += np.abs(vu) * dt  # (0 where inactive)
        self.mismatch += self._pair_mean(dv, dw) * dt
        self.speed_mismatch += np.abs(dv) * dt
        self.turn_mismatch += np.abs(dw) * dt
        rise = a - self._prev_authority
        onset = rise >= p.sharp_handover
        self.variation += np.abs(rise)  # (0 where inactive: a is held)
        self.releases += rise <= -p.sharp_handover
        self._prev_authority = a
        if brake is not None:
            b = np.nan_to_num(brake) if every else np.where(act, np.nan_to_num(brake), self._prev_brake)
            onset |= (b != self._prev_brake) & (b != 0)
            self._prev_brake = b
        self.handovers += onset if every else act & onset
        if cue is not None:
            c = np.sign(np.nan_to_num(cue))
            if not every:
                c = np.where(act, c, self._prev_cue)
            self.cue_onsets += (c != 0) & (c != self._prev_cue)  # (held where inactive: no onset)
            self._prev_cue = c
        # the jerk window: the motion and the intent now, lag and 2 lag steps ago (walkers active all along)
        self.steps += act
        if self._k >= 2 * self.lag:
            d2 = now - 2.0 * ring[(self._k - self.lag) % len(ring)] + ring[(self._k - 2 * self.lag) % len(ring)]
            excess = self._added_jolt(d2, self._k - 2 * self.lag)
            if not every:  # (all active now: active all along, a stopped walker never runs again)
                excess = np.where(act & (self.steps > 2 * self.lag), excess, 0.0)
            np.maximum(self.peak_jerk, excess * (1.0 / (self.lag * dt) ** 2), out=self.peak_jerk)
        self._k += 1

    def _hands(self, dv: FloatArray, dw: FloatArray) -> tuple[FloatArray, FloatArray]:
        """``|u_+(dv, dw)|, |u_-(dv, dw)|``: the speed at each handle."""
        p = self.params
        y = p.handle_half_width * dw
        if p.handle_forward == 0.0:
            return np.abs(dv - y), np.abs(dv + y)
        x = p.handle_forward * dw
        return np.hypot(dv - y, x), np.hypot(dv + y, x)

    def _pair_mean(self, dv: FloatArray, dw: FloatArray) -> FloatArray:
        left, right = self._hands(dv, dw)
        return 0.5 * (left + right)

    def _added_jolt(self, d2: FloatArray, j: int) -> FloatArray:
        """``max_h [|delta^2 u_h(motion)| - own_h]_+`` (module docstring)."""
        own = self._own
        slot = own[j % len(own)]
        slot[0], slot[1] = self._hands(d2[2], d2[3])
        wanted = own.max(axis=0) if j + 1 >= len(own) else own[: j + 1].max(axis=0)
        left, right = self._hands(d2[0], d2[1])
        return np.maximum(np.maximum(left - wanted[0], right - wanted[1]), 0.0)

    def walker_metrics(self, i: int) -> dict[str, float | None]:
        """The comfort metrics of walker ``i`` (:data:`COMFORT_KEYS`; ``None`` for a walker
        that never ran)."""
        p = self.params
        t = float(self.time[i])
        if t <= 0.0:
            return {k: None for k in COMFORT_KEYS}
        minutes = t / 60.0
        v_bar = max(float(self.intended_speed[i]) / t, p.min_speed)
        d = float(self.mismatch[i]) / t
        h = float(self.handovers[i]) / minutes
        cues = float(self.cue_onsets[i]) / minutes
        interventions = h + cues
        jerk = float(self.peak_jerk[i])
        tj = self.lag * self.dt
        share_h = interventions / 60.0 * p.reaction_time
        share_j = jerk * tj * tj / v_bar
        index = d / v_bar + share_h + share_j
        return {"intent_mismatch_mps": d, "intent_mismatch": d / v_bar,
                "speed_mismatch_mps": float(self.speed_mismatch[i]) / t,
                "turn_mismatch_radps": float(self.turn_mismatch[i]) / t,
                "handovers_per_min": h, "cue_onsets_per_min": cues, "interventions_per_min": interventions,
                "sharp_releases_per_min": float(self.releases[i]) / minutes,
                "authority_variation_per_min": float(self.variation[i]) / minutes, "peak_jerk_mps3": jerk,
                "intervention_share": share_h, "jerk_share": share_j, "discomfort_index": index,
                "mean_intended_speed_mps": float(self.intended_speed[i]) / t}

    def metrics(self) -> list[dict[str, float | None]]:
        """Every walker's :meth:`walker_metrics`."""
        return [self.walker_metrics(i) for i in range(self.batch)]


#: Log columns :class:`ComfortWriter` reads for the cues and the brakes (the devices'
#: applied commands, :mod:`sharewalk.devices`).
CUE_COLUMN, BRAKE_COLUMN = "act.bracelet", "act.brake"


class ComfortWriter:
    """A log writer (:class:`~sharewalk.sim.writers.LogWriter`) that feeds every logged
    row to a :class:`ComfortStatistics`: pass it in ``writers=`` of
    :func:`~sharewalk.sim.simulate_walkers` with ``log_every=1`` (the metric needs every
    step; a coarser log is refused) and, if wanted, ``keep_log=False``.

    ``intent="omega"`` reads the intended turning rate from ``omega_user``;
    ``intent="torque"`` maps the logged ``user_torque`` of a front-steering walker with
    :func:`turn_rate_from_torque` (``hand`` gives :data:`HAND_KEYS`, checked here by
    :func:`check_hand`; ``hand_stiffness`` and ``hand_damping`` may be each person's, a
    ``(B,)`` array), for torque users that give no turning rate (the steer-torque users of
    §7.5; the logged ``phi`` is the one after the step, one control step late). The
    ``strategy-comparison`` experiment does not use it: its people give their ``omega_u``.
    """

    def __init__(self, dt: float, params: ComfortParams | None = None, intent: str = "omega",
                 hand: Mapping[str, Any] | None = None) -> None:
        if intent not in ("omega", "torque"):
            raise ValueError(f"intent: expected 'omega' or 'torque', got {intent!r}")
        if intent == "torque" and not hand:
            raise ValueError(f"intent='torque' needs hand = {{{', '.join(HAND_KEYS)}}}")
        self.dt, self.params, self.intent = dt, params, intent
        self.hand = check_hand(hand) if intent == "torque" else {}
        self.statistics: ComfortStatistics | None = None

    def begin(self, batch: int, capacity_rows: int, every: int) -> None:
        if every != 1:
            raise ValueError(f"the comfort metric needs every step: log_every = 1, not {every}")
        for k in ("hand_stiffness", "hand_damping"):
            shape = np.shape(self.hand.get(k, 0.0))
            if shape not in ((), (batch,)):
                raise ValueError(f"hand.{k}: expected a number or {batch} values (one per walker), got shape {shape}")
        self.statistics = ComfortStatistics(batch, self.dt, self.params)

    def write(self, row: Mapping[str, FloatArray]) -> None:
        assert self.statistics is not None, "begin() first"
        omega_user = row["omega_user"]
        if self.intent == "torque":
            omega_user = turn_rate_from_torque(row["v_user"], row["phi"], row["phi_rate"], row["user_torque"],
                                               **self.hand)
        self.statistics.update(row["active"], row["v_user"], omega_user, row["v"], row["omega"], row["authority"],
                               row.get(CUE_COLUMN), row.get(BRAKE_COLUMN))

    def end(self) -> None:
        pass

    def metrics(self) -> list[dict[str, float | None]]:
        """Per walker (:meth:`ComfortStatistics.walker_metrics`); empty before a run."""
        return [] if self.statistics is None else self.statistics.metrics()


def comfort_from_log(log: Mapping[str, FloatArray], dt: float, params: ComfortParams | None = None
                     ) -> list[dict[str, float | None]]:
    """The comfort metrics of a full ``(T, B)`` log logged at every step (the same as a
    :class:`ComfortWriter` of the run)."""
    t = np.asarray(log["t"])
    if t.shape[0] > 1 and not math.isclose(float(t[1, 0] - t[0, 0]), dt, rel_tol=1e-6):
        raise ValueError("the comfort metric needs a log of every step (log_every = 1)")
    stats = ComfortStatistics(t.shape[1], dt, params)
    cue, brake = log.get(CUE_COLUMN), log.get(BRAKE_COLUMN)
    for k in range(t.shape[0]):
        stats.update(log["active"][k], log["v_user"][k], log["omega_user"][k], log["v"][k], log["omega"][k],
                     log["authority"][k], None if cue is None else cue[k], None if brake is None else brake[k])
    return stats.metrics()
