"""Parameters of the group layer (thesis chapter 9): the social forces, the cohesion,
the authority automaton of §9.6 and the simulated users of §9.8.

The thesis gives the forms of the forces (§9.4) but none of their constants, and of the
automaton only the thresholds of Fig 9.26 (``Theta_1 = 5 deg``, ``Theta_2 = 10 deg``).
The other values are chosen here, each in one place with its reason, in the units of the
thesis's field: forces are dimensionless, scaled so that the attraction to the waypoint
has magnitude ``kappa_a = 1``; only their directions and the threshold ``F_bar`` matter
to the automaton.

Distances are measured from the walker's footprint centre (the disc covering walker and
user, :class:`~sharewalk.models.geometry.WalkerGeometry`): the "position of the human"
of §9.4.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from .._params import ParameterError, param, validate
from ..people import ForceParams  # noqa: F401  (re-exported: defined beside the people it also pushes)


@dataclass(frozen=True, kw_only=True)
class CohesionParams:
    """``[group] cohesion``: the cohesion force of the HSFM [32] (§9.4), piecewise linear
    in the distance ``d_c`` to the group's centroid: 0 up to ``d1``, ``f_max`` from ``d2``.

    ``f_max`` above ``kappa_a`` lets the cohesion outweigh the waypoint: a walker far
    ahead of the others is pulled back, ``h_per . h_tot < 0`` holds and it waits (§9.8.2,
    Fig 9.24)."""

    d1: float = param(1.5, unit="m", symbol="d_1", source="§9.4; chosen", doc="no cohesion within this distance "
                      "of the centroid", gt=0.0, le=100.0)
    d2: float = param(4.0, unit="m", symbol="d_2", source="§9.4; chosen", doc="full cohesion beyond this distance",
                      gt=0.0, le=100.0)
    f_max: float = param(1.5, unit="", symbol="F_c^max", source="§9.4; chosen (1.5 kappa_a: a far walker waits)",
                         doc="largest cohesion force", ge=0.0, le=1e3)

    def __post_init__(self) -> None:
        validate(self)
        if not self.d2 > self.d1:
            raise ParameterError("d2", f"expected d2 > d1 (= {self.d1:g} m), got {self.d2:g}")


@dataclass(frozen=True, kw_only=True)
class SocialForceParams:
    """Strategy ``"social_force"``: the authority-sharing automaton of §9.6 (Fig 9.8).

    ``h_U`` is the heading of the total force, or of the permanent force near a local
    minimum (``h_per . h_tot < 0`` or ``|F_tot| < F_bar``, §9.6.2). The robot reorients
    the walker by (9.10) and brakes by (9.12) while ``h . h_U < cos Theta`` (entered below
    ``cos Theta_2``, left at ``cos Theta_1``: the hysteresis of §9.6.4), and brakes alone
    near a local minimum (§9.6.1)."""

    theta1: float = param(math.radians(5.0), unit="rad", symbol="Theta_1", source="§9.6.4, Fig 9.26 (5 deg)",
                          doc="the user gets the steering back when h . h_U >= cos Theta_1", gt=0.0,
                          lt=math.pi / 2)
    theta2: float = param(math.radians(10.0), unit="rad", symbol="Theta_2", source="§9.6.4, Fig 9.26 (10 deg)",
                          doc="the robot takes the steering when h . h_U < cos Theta_2", gt=0.0, lt=math.pi / 2)
    kappa: float = param(1.0, unit="1/s", symbol="kappa", source="(9.10); chosen (at most 2^alpha kappa rad/s)",
                         doc="gain of the attitude controller (9.10) [rad/s]", gt=0.0, le=100.0)
    alpha: float = param(0.25, unit="", symbol="alpha", source="(9.10), Theorem 11: alpha in (0, 1/2); chosen",
                         doc="exponent of V in (9.10): finite-time convergence", gt=0.0, lt=0.5)
    kappa_b: float = param(2.0, unit="1/s", symbol="kappa_b", source="(9.12); chosen",
                           doc="braking gain: a_robot = -kappa_b v", gt=0.0, le=100.0)
    force_min: float = param(0.2, unit="", symbol="F_bar", source="§9.6.1; chosen (0.2 kappa_a)",
                             doc="a total force below this is a local minimum: brake, h_U = h_per", gt=0.0, le=1e3)

    def __post_init__(self) -> None:
        validate(self)
        if not self.theta2 > self.theta1:
            raise ParameterError("theta2", f"expected Theta_2 > Theta_1 (= {math.degrees(self.theta1):g} deg), "
                                 f"got {math.degrees(self.theta2):g} deg")


@dataclass(frozen=True, kw_only=True)
class GroupUserParams:
    """``[user]``: the simulated users of §9.8. Forward: a proportional controller to the
    walker's ``speed_mps`` (1 m/s in the thesis), pushing only (``a_user >= 0``) and
    limited; steering: ``"uncooperative"`` users keep ``omega = 0``, ``"cooperative"``
    users turn towards the reference heading ``h_U`` the tablet shows (§9.8)."""

    speed_gain: float = param(1.0, unit="1/s", symbol="", source="§9.8 (a proportional controller); gain chosen",
                              doc="a_user = speed_gain (v_d - v), clipped to [0, max_accel]", gt=0.0, le=100.0)
    max_accel: float = param(0.5, unit="m/s^2", symbol="", source="§9.2.1 (a_user >= 0 is limited); chosen",
                             doc="largest acceleration the user gives the walker [m/s^2]", gt=0.0, le=10.0)
    steer_gain: float = param(1.5, unit="1/s", symbol="", source="§9.8 (cooperative: reduces (9.8)); chosen",
                              doc="cooperative users: omega = steer_gain (theta_U - theta), saturated", gt=0.0,
                              le=100.0)
    max_turn_rate: float = param(math.radians(60.0), unit="rad/s", symbol="", source="chosen", degrees=True,
                                 doc="fastest turn a user makes", gt=0.0, le=10.0)

    def __post_init__(self) -> None:
        validate(self)


@dataclass(frozen=True, kw_only=True)
class GroupOptions:
    """``[group]`` keys besides the route and the cohesion table."""

    waypoint_radius: float = param(1.0, unit="m", symbol="", source="§9.5.1; chosen",
                                   doc="a walker this close to its waypoint is attracted by the next one",
                                   gt=0.0, le=100.0)
    goal_radius: float = param(0.5, unit="m", symbol="", source="chosen",
                               doc="a walker this close to the last waypoint has arrived (and leaves the group)",
                               gt=0.0, le=100.0)
    communication_range: float | None = param(
        None, unit="m", symbol="", source="§9.8.2",
        doc="walkers closer than this exchange positions; unset: every walker hears every other (the exact "
            "centroid); otherwise the Metropolis consensus over the communication graph", gt=0.0, le=1e4)
    consensus_iterations: int = param(1, unit="", symbol="", source="§9.8.2; chosen",
                                      doc="Metropolis averaging rounds per control step", ge=1, le=1000)

    def __post_init__(self) -> None:
        validate(self)


@dataclass(frozen=True, kw_only=True)
class LimitCycleParams:
    """``[limit_cycle]``: the avoidance of moving people by limit cycles (§9.7).

    Around each person the walker feels, inside a closed curve, the force of the vector
    field (9.18) turned to the oval's heading (9.20)-(9.21): the oval
    ``(x1/b1)^2 + (x2/b2)^2 exp(nu x1) = 1`` with the person at ``[x_c, 0]`` of its own
    frame (the unstable equilibrium moved onto the person) and its x axis towards the
    walker's route back (the walker approaches from ``x1 > 0``). ``shape``: ``"circle"``
    (radius ``b1``, the person at the centre: (9.13)), ``"ellipse"`` (``b1``, ``b2``, the
    person at the centre) or ``"oval"`` (every constant). Its magnitude is (9.14), its
    direction of rotation (9.19). The thesis gives no values; these are chosen for a
    walker at 1 m/s among people at 1-1.5 m/s (a 0.8 m footprint each side)."""

    enabled: bool = param(True, unit="", source="§9.7", doc="avoid moving people with limit cycles (off: their "
                                                            "social-force repulsion only)")
    shape: str = param("oval", unit="", source="§9.7.1-9.7.2, Fig 9.11", doc="the closed curve",
                       choices=("circle", "ellipse", "oval"))
    b1: float = param(2.5, unit="m", symbol="b_1", source="§9.7.2; chosen", doc="semi-axis along the oval's heading "
                      "(the circle's radius)", gt=0.0, le=50.0)
    b2: float = param(1.5, unit="m", symbol="b_2", source="§9.7.2; chosen", doc="semi-axis across it", gt=0.0,
                      le=50.0)
    nu: float = param(0.5, unit="1/m", symbol="nu", source="§9.7.2; chosen (0: an ellipse)",
                      doc="deformation: the oval narrows towards the walker and widens behind the person", ge=0.0,
                      le=10.0)
    x_c: float = param(-0.8, unit="m", symbol="x_c", source="§9.7.2; chosen (|x_c| < b1)",
                       doc="where the person sits on the oval's axis, behind its centre (the unstable equilibrium)",
                       ge=-50.0, le=0.0)
    f_max: float = param(2.0, unit="", symbol="F_max", source="(9.14); chosen (2 kappa_a)",
                         doc="the limit cycle's force on its curve", ge=0.0, le=1e3)
    f_min: float = param(1.0, unit="", symbol="F_min", source="(9.14); chosen", doc="its force at the centre",
                         ge=0.0, le=1e3)
    edge_band: float = param(0.0, unit="", symbol="", source="beyond the thesis (0: (9.14) as printed)",
                             doc="a band of rho just outside the curve, -edge_band < rho < 0, where the force "
                                 "fades in smoothly from 0 to F_max instead of jumping there", ge=0.0, le=1.0)
    feedback_gain: float = param(1.0, unit="", symbol="alpha", source="(9.13) (1 in (9.18))",
                                 doc="weight of the feedback towards the curve against the rotation", gt=0.0, le=100.0)
    w1: float = param(1.0, unit="", symbol="w_1", source="(9.19); chosen", doc="weight of going round on the "
                      "waypoint's side", ge=0.0, le=100.0)
    w2: float = param(1.0, unit="", symbol="w_2", source="(9.19); chosen", doc="weight of going round on the "
                      "walker's heading's side", ge=0.0, le=100.0)
    w3: float = param(3.0, unit="", symbol="w_3", source="(9.19); chosen (safety first)",
                      doc="weight of passing behind a moving person", ge=0.0, le=100.0)
    v_bar: float = param(0.3, unit="m/s", symbol="v_bar_obs", source="(9.19), Fig 9.17; chosen",
                         doc="f4 reaches 1 at this speed of the person", gt=0.0, le=10.0)
    theta: float = param(math.radians(30.0), unit="rad", symbol="Theta", source="(9.19), Fig 9.17; chosen",
                         doc="f5 reaches 1 when the walker's and the person's headings differ by this (overtaking "
                             "below)", gt=0.0, lt=math.pi / 2)
    alpha0: float = param(math.radians(10.0), unit="rad", symbol="alpha_0", source="(9.21); chosen",
                          doc="the oval's heading turned off the person-to-walker line when it would push back",
                          ge=0.0, lt=math.pi / 2)

    def __post_init__(self) -> None:
        validate(self)
        if self.f_min > self.f_max:
            raise ParameterError("f_min", f"expected F_min <= F_max (= {self.f_max:g}), got {self.f_min:g}")
        if self.shape == "oval" and not abs(self.x_c) < self.b1:
            raise ParameterError("x_c", f"expected |x_c| < b1 (= {self.b1:g} m): the person inside the oval, "
                                 f"got {self.x_c:g}")

    def curve(self) -> tuple[float, float, float, float]:
        """``(b1, b2, nu, x_c)`` of the shape (the circle and the ellipse centred on the person)."""
        if self.shape == "circle":
            return self.b1, self.b1, 0.0, 0.0
        if self.shape == "ellipse":
            return self.b1, self.b2, 0.0, 0.0
        return self.b1, self.b2, self.nu, self.x_c
