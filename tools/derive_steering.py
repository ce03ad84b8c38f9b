#!/usr/bin/env python3
"""Symbolic derivation of ``xi_ddot`` and ``phi_d_dot`` of (7.11) (thesis §7.4.1).

Slip 5 of the spec index: the printed ``xi_ddot`` drops a ``kappa_x`` on its last term,
so the time derivatives are derived here rather than transcribed. The state is
``chi = (l_x, l_y, theta~, phi)`` with the frame abscissa ``s`` and the user's speed
``v``; the dynamics are the car-like model (7.1) on the dynamic Frenet frame (2.10):

    s_dot      = v xi_dot,                      xi_dot = cos(theta~) + kappa_x l_x
    l_x_dot    = -s_dot (1 - c(s) l_y) + v cos(theta~)
    l_y_dot    = -c(s) s_dot l_x + v sin(theta~)
    theta~_dot = v tan(phi) / d - c(s) s_dot
    phi_dot    = u_v,                            v_dot = a (any user acceleration)

A time derivative is the chain rule along these rates. ``c(s)`` and ``delta(l_y)`` stay
undefined functions until the end, when their derivatives are renamed ``dc`` (dc/ds),
``delta1``, ``delta2`` (d delta/dl_y, d^2 delta/dl_y^2). :func:`derive` returns the
expressions; run the file to print them, with the check against the printed (7.11)::

    .venv/bin/python tools/derive_steering.py

sympy is needed only here and in the tests that call :func:`derive`; the library's
numpy code (``sharewalk.control.steering_laws``) was written out from these expressions.
"""

from __future__ import annotations

import sympy as sp

#: Plain symbols of the result: state, inputs, path and approach-angle values, gains.
l_x, l_y, theta, phi, s, v = sp.symbols("l_x l_y theta phi s v", real=True)
a, u_v = sp.symbols("a u_v", real=True)  # user acceleration v_dot and steering rate
c, dc, delta0, delta1, delta2 = sp.symbols("c dc delta0 delta1 delta2", real=True)
kappa_x, kappa_theta, kappa_phi, d = sp.symbols("kappa_x kappa_theta kappa_phi d", positive=True)

_c = sp.Function("c")
_delta = sp.Function("delta")


def _rates() -> dict[sp.Symbol, sp.Expr]:
    """The flow (7.1) + (2.10) + (7.10) ``s_dot = v xi_dot``, with ``c`` still a function."""
    xi_dot = sp.cos(theta) + kappa_x * l_x
    s_dot = v * xi_dot
    return {
        s: s_dot,
        l_x: -s_dot * (1 - _c(s) * l_y) + v * sp.cos(theta),
        l_y: -_c(s) * s_dot * l_x + v * sp.sin(theta),
        theta: v * sp.tan(phi) / d - _c(s) * s_dot,
        phi: u_v,
        v: a,
    }


def _time_derivative(expr: sp.Expr, rates: dict[sp.Symbol, sp.Expr]) -> sp.Expr:
    return sum((sp.diff(expr, x) * rate for x, rate in rates.items()), sp.Integer(0))


def _plain(expr: sp.Expr) -> sp.Expr:
    """Rename ``c(s)``, ``delta(l_y)`` and their derivatives to plain symbols."""
    expr = expr.subs(sp.Derivative(_c(s), s), dc).subs(_c(s), c)
    expr = expr.subs(sp.Derivative(_delta(l_y), (l_y, 2)), delta2)
    return expr.subs(sp.Derivative(_delta(l_y), l_y), delta1).subs(_delta(l_y), delta0)


def derive() -> dict[str, sp.Expr]:
    """The quantities of (7.11) and their time derivatives, as sympy expressions.

    Keys: ``xi_dot``, ``xi_ddot``, ``gamma``, ``e_theta``, ``e_theta_dot``, ``phi_d``,
    ``phi_d_dot``, ``theta_dot`` (theta~_dot), ``l_x_dot``, ``l_y_dot``, ``eta``, ``V2``
    (7.20) and ``V2_dot`` (its derivative with ``phi_dot = u_v`` left symbolic), in the
    plain symbols of this module. ``e_theta = theta~ - delta(l_y)`` is not wrapped here
    (the wrap adds a constant multiple of 2 pi, which does not change derivatives).
    Raises ``AssertionError`` if ``phi_d_dot`` depends on the user's acceleration (it
    must not: Remark 1).
    """
    rates = _rates()
    xi_dot = sp.cos(theta) + kappa_x * l_x
    slope = sp.diff(_delta(l_y), l_y)
    gamma = _c(s) * xi_dot + slope * (-_c(s) * xi_dot * l_x + sp.sin(theta))
    e_theta = theta - _delta(l_y)
    w = d * (gamma - kappa_theta * e_theta)
    phi_d = sp.atan(w)
    xi_ddot = _time_derivative(xi_dot, rates)
    phi_d_dot = _time_derivative(phi_d, rates)
    e_theta_dot = _time_derivative(e_theta, rates)
    e_phi = phi - phi_d
    eta = 4 * e_theta * sp.cos(e_phi / 2) / (d * sp.cos(phi_d) * sp.cos(phi))
    V2 = e_theta**2 / 2 + 1 - sp.cos(e_phi / 2)
    V2_dot = _time_derivative(V2, rates)
    out = {
        "xi_dot": xi_dot, "xi_ddot": xi_ddot, "gamma": gamma, "e_theta": e_theta,
        "e_theta_dot": e_theta_dot, "phi_d": phi_d, "phi_d_dot": phi_d_dot,
        "theta_dot": rates[theta], "l_x_dot": rates[l_x], "l_y_dot": rates[l_y],
        "eta": eta, "V2": V2, "V2_dot": V2_dot,
    }
    out = {k: _plain(e) for k, e in out.items()}
    assert not out["phi_d_dot"].has(a), "phi_d_dot must not depend on dv/dt (Remark 1)"
    assert not out["phi_d_dot"].has(u_v), "phi_d_dot must not depend on the steering rate"
    return out


def printed() -> dict[str, sp.Expr]:
    """``xi_ddot`` and ``phi_d_dot`` exactly as printed in (7.11), in the same symbols.

    The printed ``phi_d_dot`` is written in terms of ``xi_ddot``; it is returned twice:
    with the printed ``xi_ddot`` (``phi_d_dot``) and with the derived one
    (``phi_d_dot_fixed``), to show whether anything but slip 5 differs.
    """
    xi_dot = sp.cos(theta) + kappa_x * l_x
    theta_dot = v * sp.tan(phi) / d - c * v * xi_dot
    l_x_dot = -v * xi_dot * (1 - c * l_y) + v * sp.cos(theta)
    l_y_dot = -c * v * xi_dot * l_x + v * sp.sin(theta)
    xi_ddot_printed = (-sp.sin(theta) * (v / d * sp.tan(phi) - c * v * xi_dot)
                       - kappa_x * v * xi_dot * (1 - c * l_y) + v * sp.cos(theta))
    gamma = xi_dot * c + delta1 * (-c * xi_dot * l_x + sp.sin(theta))
    e_theta = theta - delta0
    w = d * (gamma - kappa_theta * e_theta)

    def phi_d_dot(xi_ddot: sp.Expr) -> sp.Expr:
        braces = (c * xi_ddot + dc * v * xi_dot**2 + delta2 * v * (-c * xi_dot * l_x + sp.sin(theta)) ** 2
                  - delta1 * (xi_ddot * c * l_x + xi_dot * (dc * v * xi_dot * l_x + c * l_x_dot)
                              - theta_dot * sp.cos(theta))
                  - kappa_theta * (theta_dot - delta1 * l_y_dot))
        return d / (1 + w**2) * braces

    xi_ddot_fixed = derive()["xi_ddot"]
    return {"xi_ddot": xi_ddot_printed, "phi_d_dot": phi_d_dot(xi_ddot_printed),
            "phi_d_dot_fixed": phi_d_dot(xi_ddot_fixed)}


def main() -> None:
    ex = derive()
    pr = printed()
    for key in ("xi_dot", "gamma", "e_theta", "phi_d", "theta_dot", "l_x_dot", "l_y_dot", "e_theta_dot"):
        print(f"{key} =\n    {sp.simplify(ex[key])}\n")
    print(f"xi_ddot (derived) =\n    {sp.factor_terms(sp.expand(ex['xi_ddot']))}\n")
    print(f"phi_d_dot (derived) =\n    {ex['phi_d_dot']}\n")
    print("printed xi_ddot - derived xi_ddot =", sp.simplify(pr["xi_ddot"] - ex["xi_ddot"]))
    diff = sp.simplify(sp.expand(pr["phi_d_dot_fixed"] - ex["phi_d_dot"]))
    print("printed phi_d_dot (with the derived xi_ddot) - derived phi_d_dot =", diff)
    w = ex["phi_d"].args[0]  # phi_d = atan(w)
    diff_slip = sp.factor(sp.simplify(sp.expand((pr["phi_d_dot"] - ex["phi_d_dot"]) * (1 + w**2))))
    print("printed phi_d_dot (with the printed xi_ddot) - derived phi_d_dot =", diff_slip, "/ (1 + w^2),",
          "w = d (gamma - kappa_theta e_theta)")
    print("phi_d_dot depends on v_dot:", ex["phi_d_dot"].has(a))
    print("phi_d_dot / v is free of v:", not sp.simplify(ex["phi_d_dot"] / v).has(v))


if __name__ == "__main__":
    main()
