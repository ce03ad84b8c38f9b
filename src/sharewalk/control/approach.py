"""Approaching angles ``delta(l)`` (thesis §2.2.3, §4.4) and the critical distance.

``delta(l)`` is the attitude, relative to the Frenet frame, that the walker should have
to approach the path from the lateral distance ``l``. Theorems 2 and 3 need it to be
continuous, odd, strictly monotonic (decreasing), with ``delta(l) l < 0`` for ``l != 0``
and ``|delta| < pi/2``; :func:`check_approach_angle` tests these properties numerically
for any candidate.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._params import ParameterError, param, validate

FloatArray = NDArray[np.float64]

#: Gain ``k`` of (4.10), ``delta(l) = -pi/2 tanh(k l)``; the thesis uses k = 1/2 (4.10)
#: and k = 1 in some experiments.
DEFAULT_APPROACH_GAIN = 0.5


@dataclass(frozen=True, kw_only=True)
class TanhApproach:
    """``delta(l) = -(pi/2) tanh(k l)``, equation (4.10) (Fig 2.9 with k = 1/2)."""

    k: float = param(DEFAULT_APPROACH_GAIN, unit="1/m", symbol="k", source="(4.10); plausible range chosen",
                     doc="approach gain", gt=0.0, le=100.0)

    def __post_init__(self) -> None:
        validate(self)

    def delta(self, l: ArrayLike) -> FloatArray:
        """Approaching angle [rad] at lateral distance ``l`` [m]."""
        return -0.5 * np.pi * np.tanh(self.k * np.asarray(l, dtype=float))

    def ddelta(self, l: ArrayLike) -> FloatArray:
        """``d delta / dl`` [rad/m]."""
        return self.derivatives(l)[1]

    def d2delta(self, l: ArrayLike) -> FloatArray:
        """``d^2 delta / dl^2`` [rad/m^2]."""
        return self.derivatives(l)[2]

    def derivatives(self, l: ArrayLike) -> tuple[FloatArray, FloatArray, FloatArray]:
        """``(delta(l), delta'(l), delta''(l))`` [rad, rad/m, rad/m^2] sharing one ``tanh``
        (the terms of (5.6) and (7.11); the one implementation of (4.10) and its
        derivatives)."""
        return tanh_terms(l, self.k)

    def delta_and_slope(self, l: FloatArray) -> tuple[FloatArray, FloatArray]:
        """``(delta(l), delta'(l))`` of :meth:`derivatives`."""
        delta, slope, _ = self.derivatives(l)
        return delta, slope

    def inverse(self, angle: ArrayLike) -> FloatArray:
        """``delta^-1(angle)`` [m] for ``|angle| < pi/2``."""
        a = np.asarray(angle, dtype=float)
        if np.any(np.abs(a) >= 0.5 * np.pi):
            raise ValueError("the approaching angle only takes values in (-pi/2, pi/2)")
        return -np.arctanh(a / (0.5 * np.pi)) / self.k

    def critical_distance(self, threshold: float) -> float:
        """``l_o = |delta^-1(Theta)|`` [m] of Theorem 2 for an attitude tolerance
        ``Theta`` [rad] in (0, pi/2): the walker keeps approaching the path while
        ``|l| > l_o`` if ``|e_theta| < Theta``."""
        if not 0.0 < threshold < 0.5 * math.pi:
            raise ParameterError("threshold", f"expected a value in (0, pi/2) rad, got {threshold!r}")
        return float(abs(self.inverse(threshold)))


def tanh_terms(l: ArrayLike, k: float) -> tuple[FloatArray, FloatArray, FloatArray]:
    """``(delta(l), delta'(l), delta''(l))`` of ``delta(l) = -pi/2 tanh(k l)`` (4.10): the
    one numpy implementation (:meth:`TanhApproach.derivatives`; the compiled kernels of
    :mod:`sharewalk.control.laws` repeat it for one walker and are tested equal)."""
    t = np.tanh(k * np.asarray(l, dtype=float))
    sech2 = 1.0 - t * t
    return -0.5 * np.pi * t, -0.5 * np.pi * k * sech2, np.pi * k * k * sech2 * t


def check_approach_angle(delta: Callable[[FloatArray], FloatArray], *, extent: float = 10.0,
                         n: int = 20001) -> None:
    """Raise ``ValueError`` unless ``delta`` has the properties Theorems 2-3 require.

    Sampled on ``[-extent, extent]`` metres: ``delta(0) = 0``, odd, strictly decreasing
    (so ``delta(l) l < 0``) and bounded by ``pi/2`` in absolute value.
    """
    l = np.linspace(-extent, extent, n)
    d = np.asarray(delta(l), dtype=float)
    if not np.all(np.isfinite(d)):
        raise ValueError("approaching angle is not finite")
    if abs(float(delta(np.array([0.0]))[0])) > 1e-12:
        raise ValueError("approaching angle must satisfy delta(0) = 0")
    if not np.allclose(d, -d[::-1], atol=1e-12):
        raise ValueError("approaching angle must be odd")
    slope = np.diff(d)
    saturated = np.abs(d[1:]) >= 0.5 * np.pi * (1.0 - 1e-12)  # tanh rounds to 1 in floating point
    if not np.all((slope < 0) | ((slope <= 0) & saturated)):
        raise ValueError("approaching angle must be strictly decreasing (delta(l) l < 0)")
    if not np.all(np.abs(d) <= 0.5 * np.pi):
        raise ValueError("approaching angle must satisfy |delta| < pi/2")
