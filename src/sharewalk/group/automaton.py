"""The transition of the authority-sharing automaton of thesis §9.6 (Fig 9.8) and the
attitude controller (9.10), as vectorized functions (the numpy definition the compiled
step of :mod:`.step` is tested against)."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from .forces import heading_of

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]


def attitude_rate(hx: FloatArray, hy: FloatArray, ux: FloatArray, uy: FloatArray, kappa: float,
                  alpha: float) -> FloatArray:
    """(9.10): ``omega = -kappa V^alpha sign(h_U^x h^y - h_U^y h^x)``, ``V = 1 - h . h_U``."""
    v = np.maximum(1.0 - (hx * ux + hy * uy), 0.0)
    return -kappa * v**alpha * np.sign(ux * hy - uy * hx)


def automaton(q: BoolArray, hx: FloatArray, hy: FloatArray, total: tuple[FloatArray, FloatArray],
              permanent: tuple[FloatArray, FloatArray], cos_theta1: float, cos_theta2: float, force_min: float
              ) -> tuple[BoolArray, BoolArray, FloatArray, FloatArray]:
    """One transition of Fig 9.8: ``(q, lm, h_U)`` from the last ``q``, the heading
    ``h = (hx, hy)`` and the total and permanent forces.

    ``lm`` (a local minimum, §9.6.1): ``h_per . h_tot < 0`` or ``|F_tot| < F_bar``;
    ``h_U = h_per`` where ``lm``, else ``h_tot`` (§9.6.2); ``q`` (the robot steers) is
    set when ``h . h_U < cos Theta_2`` and kept while ``h . h_U < cos Theta_1`` (§9.6.4).
    A vanishing permanent force (the thesis's waypoints and vortex fields exclude it)
    gives ``h_per = h``: no reorientation, and braking."""
    tx, ty, tmag = heading_of(*total)
    px, py, pmag = heading_of(*permanent)
    px, py = np.where(pmag > 0.0, px, hx), np.where(pmag > 0.0, py, hy)
    lm = (px * tx + py * ty < 0.0) | (tmag < force_min) | (pmag == 0.0)
    ux, uy = np.where(lm, px, tx), np.where(lm, py, ty)
    c = hx * ux + hy * uy
    q_next = np.where(q, c < cos_theta1, c < cos_theta2)
    return q_next, lm, ux, uy
