"""Per-step metrics of the steering strategies (thesis chapter 7).

Counted at every simulation step from what reached the walker:

* ``cooperation_index_a2``: the cooperation index (7.23),
  ``I_c = (1 / L_path * integral of (i_r^2 + i_l^2) ds)^-1`` [A^-2], with the measured
  q-axis currents of the right and left steering motors and ``s`` the abscissa of the
  walker's closest point on the path (only its progress counts, so a still walker adds
  nothing). ``None`` in JSON when no current flowed over any progress (infinite index);
* ``rigid_time_fraction``: share of the steps in velocity tracking (``q = 1``);
* ``rigid_activations``: switches to velocity tracking (one at t = 0 if the run starts
  rigid);
* ``max_steering_deg``: largest ``|phi|`` of the virtual front wheel;
* ``mean_kappa_p``: mean stiffness ``kappa_p`` (7.16) over the compliant steps
  (``q = 0``), ``None`` without any.

Over a batch, the cooperation index is that of the mean energy, ``1 / mean(1 / I_c)``
(the harmonic mean: one walker without current does not make the batch infinite).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .columns import Column, columns_from_rows, largest, mean, optional, ratio, total

FloatArray = NDArray[np.float64]


class SteeringMetrics:
    """Accumulates the chapter-7 metrics for a batch (see the module docstring)."""

    keys = ("cooperation_index_a2", "rigid_time_fraction", "rigid_activations", "max_steering_deg", "mean_kappa_p")

    def __init__(self, batch: int, walker: Any, path: Any) -> None:
        self.length = float(path.length)
        z = np.zeros(batch)
        self.energy = z.copy()
        self.prev_s: FloatArray | None = None
        self.rigid_steps = np.zeros(batch, dtype=np.int64)
        self.activations = np.zeros(batch, dtype=np.int64)
        self.prev_rigid = np.zeros(batch, dtype=bool)
        self.max_phi = z.copy()
        self.kp_sum = z.copy()
        self.kp_n = np.zeros(batch, dtype=np.int64)

    def update(self, active: NDArray[np.bool_], command: Any, applied: Any, motion: Any, intent: Any,
               s_closest: FloatArray | None = None) -> None:
        ex = motion.extras
        if s_closest is not None:
            if self.prev_s is not None and "i_right" in ex:
                ds = np.maximum(s_closest - self.prev_s, 0.0)
                self.energy += np.where(active, (ex["i_right"] ** 2 + ex["i_left"] ** 2) * ds, 0.0)
            self.prev_s = np.where(active, s_closest, self.prev_s if self.prev_s is not None else s_closest)
        mode = applied.actuators.get("steer_mode")
        rigid = active & (np.asarray(mode) > 0.5) if mode is not None else np.zeros_like(active)
        self.rigid_steps += rigid
        self.activations += rigid & ~self.prev_rigid
        self.prev_rigid = np.where(active, rigid, self.prev_rigid)
        if "phi" in ex:
            self.max_phi = np.where(active, np.maximum(self.max_phi, np.abs(ex["phi"])), self.max_phi)
        kp = applied.signals.get("kappa_p")
        if kp is not None:
            compliant = active & ~rigid
            self.kp_sum += np.where(compliant, kp, 0.0)
            self.kp_n += compliant

    def walker_columns(self, steps: NDArray[np.int64], step_dt: float, sel: slice = slice(None)) -> dict[str, Column]:
        """The metrics of the walkers ``sel`` (simulated ``steps`` each) as columns."""
        energy = self.energy[sel] / self.length
        flows = energy > 0.0
        kp_n = self.kp_n[sel]
        return {
            "cooperation_index_a2": Column(np.where(flows, 1.0 / np.where(flows, energy, 1.0), math.inf)),
            "rigid_time_fraction": Column(ratio(self.rigid_steps[sel], steps)),
            "rigid_activations": Column(self.activations[sel].astype(np.int64)),
            "max_steering_deg": Column(np.degrees(self.max_phi[sel])),
            "mean_kappa_p": optional(ratio(self.kp_sum[sel], kp_n), kp_n != 0),
        }

    def walker_metrics(self, i: int, steps: int, step_dt: float) -> dict[str, Any]:
        i = range(len(self.rigid_steps))[i]
        cols = self.walker_columns(np.array([steps]), step_dt, slice(i, i + 1))
        return {k: c.item(0) for k, c in cols.items()}

    @staticmethod
    def aggregate_columns(cols: Mapping[str, Column]) -> dict[str, Any]:
        """Batch values: means, total activations, the largest steering angle."""
        energy = float(np.mean(1.0 / cols["cooperation_index_a2"].present()))
        return {
            "cooperation_index_a2": 1.0 / energy if energy > 0.0 else math.inf,
            "rigid_time_fraction": mean(cols["rigid_time_fraction"]),
            "rigid_activations": int(total(cols["rigid_activations"])),
            "max_steering_deg": largest(cols["max_steering_deg"]),
            "mean_kappa_p": mean(cols["mean_kappa_p"]),
        }

    @staticmethod
    def aggregate(per_walker: Sequence[Mapping[str, Any]]) -> dict[str, Any]:
        """:meth:`aggregate_columns` of per-walker dicts."""
        return SteeringMetrics.aggregate_columns(columns_from_rows(per_walker))
