"""Per-step metrics of simulated passivity (thesis chapter 6).

Counted at every simulation step (whatever the logging rate) from what reached the
walker, like the device counters of chapter 5:

* ``robot_time_fraction``: share of the walker's steps with the robot in control;
* ``robot_windows``: robot-in-control windows (hand-overs from user to robot);
* ``max_wheel_speed_ratio``: largest commanded rear-wheel rim speed over the estimated
  ``v_user`` the robot uses, during robot control: the guarantee of never pulling the
  user (<= 1);
* ``max_measured_wheel_speed_ratio``: the same with the wheel speeds the encoders
  measured (motor lag and noise included) over the simulated user's true speed; the
  user's own turning can push it above 1 in the first motor time constants of a window;
* ``max_settled_wheel_speed_ratio``: the same once the motors have settled, from
  :data:`SETTLE_TIME_CONSTANTS` motor time constants after a window opened (the robot
  window timer ``tau_R``): a walker faster than its user there is the robot's doing;
* ``mean_speed_ratio``: mean of ``v / v_user`` (walker speed over the user's true
  speed) during robot control (steps where the user walks, ``v_user > 0.05 m/s``);
* ``speed_estimate_rmse_mps``: RMS error of the robot's ``v_user`` estimate against the
  user's true speed over the steps after the first estimate;
* ``robot_distance_user_still_m``: distance [m] the motors drove the walker while the
  user stood (true speed <= 0.05 m/s): (6.7)-(6.8) cannot see a user who stops inside a
  robot window, which then runs on for up to ``T_R``;
* ``robot_windows_user_still``: robot windows that opened while the user stood (true
  speed <= 0.05 m/s): the robot must not take over a standing user; only a user who
  stops in the very step a window opens can be counted (the encoders report the
  previous step, as for a stop inside a robot window);
* ``min_robot_wheel_speed_mps``: lowest true rear-wheel rim speed [m/s] during robot
  control; negative when a wheel rolled backwards with the motors on (a hand-over while
  the user turned on the spot, or a command below 0), ``None`` without robot steps.

Ratios and means are ``None`` (JSON null) for a walker without robot steps (or without
an estimate); batch means are over the walkers that have a value.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .columns import Column, columns_from_rows, largest, mean, optional, ratio, smallest, total

FloatArray = NDArray[np.float64]

#: Motor time constants after a robot window opened from which the wheels count as
#: settled (``max_settled_wheel_speed_ratio``): the first-order lag has covered 95 %.
SETTLE_TIME_CONSTANTS = 3.0
#: Below this true user speed [m/s] the speed ratio is not counted (a standing user).
MIN_WALKING_SPEED = 0.05


class PassivityMetrics:
    """Accumulates the chapter-6 metrics for a batch (see the module docstring)."""

    keys = ("robot_time_fraction", "robot_windows", "max_wheel_speed_ratio", "max_measured_wheel_speed_ratio",
            "max_settled_wheel_speed_ratio",
            "mean_speed_ratio", "speed_estimate_rmse_mps", "robot_distance_user_still_m",
            "robot_windows_user_still", "min_robot_wheel_speed_mps")

    def __init__(self, batch: int, walker: Any, path: Any = None) -> None:
        self.r = float(walker.geometry.wheel_radius)
        z = np.zeros(batch)
        self.robot_steps = np.zeros(batch, dtype=np.int64)
        self.windows = np.zeros(batch, dtype=np.int64)
        self.prev = np.zeros(batch, dtype=bool)
        self.max_ratio = z.copy()
        self.max_measured = z.copy()
        self.max_settled = z.copy()
        self.settled_steps = np.zeros(batch, dtype=np.int64)
        self.settle_time = SETTLE_TIME_CONSTANTS * float(walker.hardware.motor_time_constant)
        self.speed_sum = z.copy()
        self.speed_n = np.zeros(batch, dtype=np.int64)
        self.err_sq = z.copy()
        self.err_n = np.zeros(batch, dtype=np.int64)
        self.still_distance = z.copy()
        self.still_windows = np.zeros(batch, dtype=np.int64)
        self.min_wheel = np.full(batch, np.inf)
        self.dt: float | None = None

    def update(self, active: NDArray[np.bool_], command: Any, applied: Any, motion: Any, intent: Any,
               s_closest: FloatArray | None = None) -> None:
        robot = active & (np.asarray(applied.authority) > 0.5)
        self.robot_steps += robot
        opens = robot & ~self.prev
        self.windows += opens
        self.still_windows += opens & ~(intent.v > MIN_WALKING_SPEED)
        self.prev = np.where(active, robot, self.prev)
        wheels = [motion.extras.get(n) for n in ("wheel_right", "wheel_left")]
        if wheels[0] is not None and wheels[1] is not None:
            slowest = self.r * np.minimum(wheels[0], wheels[1])
            self.min_wheel = np.where(robot, np.minimum(self.min_wheel, slowest), self.min_wheel)
        sig = applied.signals
        v_hat = sig.get("v_hat")
        refs = [applied.actuators.get(n) for n in ("motor_right", "motor_left")]
        if v_hat is not None and refs[0] is not None and refs[1] is not None:
            fastest = self.r * np.maximum(refs[0], refs[1])
            ratio = np.where(v_hat > 1e-9, fastest / np.where(v_hat > 1e-9, v_hat, 1.0),
                             np.where(fastest > 1e-9, np.inf, 0.0))
            self.max_ratio = np.where(robot, np.maximum(self.max_ratio, ratio), self.max_ratio)
        walking = intent.v > MIN_WALKING_SPEED
        safe_user = np.where(walking, intent.v, 1.0)
        enc = [motion.extras.get(n) for n in ("enc_right", "enc_left")]
        if enc[0] is not None and enc[1] is not None:
            measured = self.r * np.maximum(enc[0], enc[1]) / safe_user
            self.max_measured = np.where(robot & walking, np.maximum(self.max_measured, measured), self.max_measured)
            tau_r = sig.get("tau_r")
            if tau_r is not None:
                settled = robot & walking & (tau_r >= self.settle_time)
                self.max_settled = np.where(settled, np.maximum(self.max_settled, measured), self.max_settled)
                self.settled_steps += settled
        still = robot & ~walking
        self.still_distance += np.where(still, np.abs(motion.v), 0.0)  # times dt in walker_metrics
        counted = robot & walking
        self.speed_sum += np.where(counted, motion.v / safe_user, 0.0)
        self.speed_n += counted
        est = sig.get("estimated")
        if v_hat is not None and est is not None:
            ok = active & (est > 0.5)
            self.err_sq += np.where(ok, (v_hat - intent.v) ** 2, 0.0)
            self.err_n += ok

    def walker_columns(self, steps: NDArray[np.int64], step_dt: float, sel: slice = slice(None)) -> dict[str, Column]:
        """The metrics of the walkers ``sel`` (simulated ``steps`` each) as columns."""
        robot_steps = self.robot_steps[sel]
        robot = robot_steps > 0
        min_wheel = self.min_wheel[sel]
        speed_n, err_n = self.speed_n[sel], self.err_n[sel]
        return {
            "robot_time_fraction": Column(ratio(robot_steps, steps)),
            "robot_windows": Column(self.windows[sel].astype(np.int64)),
            "max_wheel_speed_ratio": optional(self.max_ratio[sel].copy(), robot),
            "max_measured_wheel_speed_ratio": optional(self.max_measured[sel].copy(), robot),
            "max_settled_wheel_speed_ratio": optional(self.max_settled[sel].copy(), self.settled_steps[sel] > 0),
            "mean_speed_ratio": optional(ratio(self.speed_sum[sel], speed_n), speed_n != 0),
            "speed_estimate_rmse_mps": optional(np.sqrt(ratio(self.err_sq[sel], err_n)), err_n != 0),
            "robot_distance_user_still_m": Column(self.still_distance[sel] * step_dt),
            "robot_windows_user_still": Column(self.still_windows[sel].astype(np.int64)),
            "min_robot_wheel_speed_mps": optional(min_wheel.copy(), robot & np.isfinite(min_wheel)),
        }

    def walker_metrics(self, i: int, steps: int, step_dt: float) -> dict[str, Any]:
        i = range(len(self.robot_steps))[i]
        cols = self.walker_columns(np.array([steps]), step_dt, slice(i, i + 1))
        return {k: c.item(0) for k, c in cols.items()}

    @staticmethod
    def aggregate_columns(cols: Mapping[str, Column]) -> dict[str, Any]:
        """Batch values: mean fractions, ratios and errors (over the walkers that have
        them), total windows and still distance, worst ratios and wheel speed."""
        get = cols.get  # the ratios and means may be missing from older dicts
        return {
            "robot_time_fraction": mean(get("robot_time_fraction")),
            "robot_windows": int(total(cols["robot_windows"])),
            "max_wheel_speed_ratio": largest(get("max_wheel_speed_ratio")),
            "max_measured_wheel_speed_ratio": largest(get("max_measured_wheel_speed_ratio")),
            "max_settled_wheel_speed_ratio": largest(get("max_settled_wheel_speed_ratio")),
            "mean_speed_ratio": mean(get("mean_speed_ratio")),
            "speed_estimate_rmse_mps": mean(get("speed_estimate_rmse_mps")),
            "robot_distance_user_still_m": float(total(cols["robot_distance_user_still_m"])),
            "robot_windows_user_still": int(total(get("robot_windows_user_still"))),
            "min_robot_wheel_speed_mps": smallest(get("min_robot_wheel_speed_mps")),
        }

    @staticmethod
    def aggregate(per_walker: Sequence[Mapping[str, Any]]) -> dict[str, Any]:
        """:meth:`aggregate_columns` of per-walker dicts."""
        return PassivityMetrics.aggregate_columns(columns_from_rows(per_walker))
