"""Hybrid logic shared by the sharp-allocation strategies (thesis §4.3.1, §5.3.1).

Pure, vectorized functions of the current logic state and the attitude error, so that
every switching condition can be tested exactly at its thresholds.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]


def dead_zone_sign(e_theta: FloatArray, epsilon: float) -> FloatArray:
    """``g(e_theta, epsilon_q)`` of (5.2): ``sign(e_theta)`` where ``|e_theta| >= epsilon``,
    0 inside the dead zone ``|e_theta| < epsilon``."""
    e = np.asarray(e_theta, dtype=float)
    return np.where(np.abs(e) >= epsilon, np.sign(e), 0.0)


def hysteresis(q: FloatArray, abs_e: FloatArray, low: float, high: float) -> FloatArray:
    """One evaluation of the hysteresis automaton (4.8)-(4.9) on ``|e_theta|``.

    The jump sets are closed: ``q = 0`` jumps to 1 when ``|e| >= high`` (set D_0) and
    ``q = 1`` jumps to 0 when ``|e| <= low`` (set D_1); otherwise ``q`` flows unchanged,
    so between the thresholds the mode depends on the history. Requires ``high > low``.
    """
    on = (q < 0.5) & (abs_e >= high)
    off = (q > 0.5) & (abs_e <= low)
    return np.where(on, 1.0, np.where(off, 0.0, q))


def sharp_switch(mode: FloatArray, sign: FloatArray, e_theta: FloatArray, low: float, high: float,
                 epsilon: float) -> tuple[FloatArray, FloatArray]:
    """The sharp-allocation automaton of (5.3) (brakes: ``q``, ``sigma``) and of (5.10)
    (bracelets: ``p``, ``psi``): the mode follows :func:`hysteresis` on ``|e_theta|``; at a
    jump the held sign is reset to ``-g(e_theta, epsilon)``, otherwise it keeps its value
    (zero flow)."""
    new = hysteresis(mode, np.abs(e_theta), low, high)
    return new, np.where(new != mode, -dead_zone_sign(e_theta, epsilon), sign)
