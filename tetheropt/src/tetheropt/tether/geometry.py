"""Positions and velocities of the payload, the mother and any mass of the chain.

Conventions (all nondimensional: lengths in units of the reference length ``L``, time
``nu = omega_s t``, so velocities are in units of ``L omega_s``):

* Inertial rendezvous frame ``O(X, Y)`` at the Earth's centre; ``X`` through the point where the
  mother and the payload would cross at the same instant (``nu = 0``), motion counter-clockwise.
* The mother is at angle ``nu`` on radius ``rs = R_s / L`` (seed Eq. 13), the payload at angle
  ``nu_p = k nu`` with ``k = (R_s / R_p)^(3/2)`` on radius ``rp = R_p / L`` (Eqs. 11-12).
* Hill frame at the mother: ``x`` radial outward, ``y`` along the orbital velocity. A Hill-frame
  point ``(x, y)`` is at ``X = (rs + x) cos nu - y sin nu``, ``Y = (rs + x) sin nu + y cos nu``.
* Mass ``j`` of the chain is at ``-sum_{i <= j} Lambda_i (cos theta_i, sin theta_i)`` (see
  :mod:`tetheropt.tether.model` for the angle convention).

With these, the capture point at the tip of a two-segment chain is

    X_c = (rs - l1 cos th1 - l2 cos th2) cos nu + (l1 sin th1 + l2 sin th2) sin nu
    Y_c = (rs - l1 cos th1 - l2 cos th2) sin nu - (l1 sin th1 + l2 sin th2) cos nu.

The seed's Eqs. (14)-(16) have ``+`` in the ``Y`` line: with that sign the transform is not a
rotation (``X_c^2 + Y_c^2`` would depend on ``nu`` for a rigid chain), so it is an OCR or
typesetting error; the ``X`` line agrees with the rotation above. The distance of Eq. (17) is
frame independent, so the cost is evaluated in the Hill frame, where the payload's offset from
the mother, ``(rp cos d - rs, rp sin d)`` with ``d = (k - 1) nu``, has no cancellation of large
radii (``rp cos d - rs = (rp - rs) - 2 rp sin^2(d / 2)``).
"""

from __future__ import annotations

from functools import lru_cache

import casadi as ca
import numpy as np


def kepler_ratio(rs: float, rp: float) -> float:
    """``k = (R_s / R_p)^(3/2)``: payload angle per mother angle on circular orbits (Eq. 11)."""
    return float((rs / rp) ** 1.5)


def payload_hill_expr(nu: ca.SX, rs: float, rp: float) -> tuple[ca.SX, ca.SX]:
    """Payload position and velocity (d/dnu) in the Hill frame as CasADi expressions."""
    d = (kepler_ratio(rs, rp) - 1.0) * nu
    rate = kepler_ratio(rs, rp) - 1.0
    pos = ca.vertcat((rp - rs) - 2.0 * rp * ca.sin(0.5 * d) ** 2, rp * ca.sin(d))
    vel = ca.vertcat(-rp * rate * ca.sin(d), rp * rate * ca.cos(d))
    return pos, vel


def node_hill_expr(x: ca.SX, n: int, node: int) -> tuple[ca.SX, ca.SX]:
    """Hill-frame position and velocity of mass ``node`` (1 = AM next to the mother, n = tip)."""
    if not 1 <= node <= n:
        raise ValueError(f"capture node must be in 1..{n}, got {node}")
    th, lam, dth, dlam = (x[i * n : (i + 1) * n] for i in range(4))
    pos, vel = ca.SX.zeros(2), ca.SX.zeros(2)
    for i in range(node):
        c, s = ca.cos(th[i]), ca.sin(th[i])
        pos -= lam[i] * ca.vertcat(c, s)
        vel -= dlam[i] * ca.vertcat(c, s) + lam[i] * dth[i] * ca.vertcat(-s, c)
    return pos, vel


def hill_to_inertial_expr(nu: ca.SX, rs: float, pos: ca.SX, vel: ca.SX) -> tuple[ca.SX, ca.SX]:
    """Inertial position and velocity of a Hill-frame point (frame rate 1 in nondimensional time)."""
    c, s = ca.cos(nu), ca.sin(nu)
    rot = ca.vertcat(ca.horzcat(c, -s), ca.horzcat(s, c))
    rel = ca.vertcat(rs + pos[0], pos[1])
    spin = ca.vertcat(-rel[1], rel[0])
    return rot @ rel, rot @ (vel + spin)


@lru_cache(maxsize=64)
def geometry_function(n: int, node: int, rs: float, rp: float) -> ca.Function:
    """``(nu, x) -> (capture_hill, capture_vel_hill, payload_hill, payload_vel_hill,
    capture_inertial, capture_vel_inertial, payload_inertial, payload_vel_inertial)``."""
    nu, x = ca.SX.sym("nu"), ca.SX.sym("x", 4 * n)
    c_pos, c_vel = node_hill_expr(x, n, node)
    p_pos, p_vel = payload_hill_expr(nu, rs, rp)
    ci_pos, ci_vel = hill_to_inertial_expr(nu, rs, c_pos, c_vel)
    pi_pos, pi_vel = hill_to_inertial_expr(nu, rs, p_pos, p_vel)
    return ca.Function(
        "geometry",
        [nu, x],
        [c_pos, c_vel, p_pos, p_vel, ci_pos, ci_vel, pi_pos, pi_vel],
        ["nu", "x"],
        ["capture", "capture_vel", "payload", "payload_vel", "capture_I", "capture_vel_I", "payload_I", "payload_vel_I"],
    )


def evaluate(n: int, node: int, rs: float, rp: float, nu: np.ndarray, x: np.ndarray) -> dict[str, np.ndarray]:
    """All geometry outputs along a history (``nu`` of shape ``(m,)``, ``x`` of shape ``(4n, m)``).

    Returns arrays of shape ``(2, m)`` keyed by the output names of :func:`geometry_function`.
    """
    nu = np.atleast_1d(np.asarray(nu, dtype=float))
    fn = geometry_function(n, node, float(rs), float(rp)).map(nu.size)
    out = fn(nu[None, :], np.asarray(x, dtype=float).reshape(4 * n, nu.size))
    names = geometry_function(n, node, float(rs), float(rp)).name_out()
    return {name: np.asarray(val) for name, val in zip(names, out)}


def all_nodes_hill(n: int, x: np.ndarray) -> np.ndarray:
    """Hill-frame positions of every mass along a history, shape ``(n, 2, m)``, units of ``L``."""
    xs = ca.SX.sym("x", 4 * n)
    fn = ca.Function("nodes", [xs], [ca.vec(ca.horzcat(*[node_hill_expr(xs, n, j)[0] for j in range(1, n + 1)]))])
    x = np.asarray(x, dtype=float).reshape(4 * n, -1)
    m = x.shape[1]
    flat = np.asarray(fn.map(m)(x))  # (2 n, m): column j of the (2, n) positions at rows 2 j, 2 j + 1
    return flat.reshape(n, 2, m)
