"""Frames and pure geometry of the truth simulator (no dynamics), NumPy, SI units.

* **ECI frame** (metres, seconds): origin at the Earth's centre, ``X`` along the rendezvous line
  (where the mother and the payload cross at ``t = 0``), ``Z`` along the mother's orbit normal,
  ``Y = Z x X``; the mother's reference circular orbit is ``R_s (cos omega_s t, sin omega_s t, 0)``.
* **Hill (LVLH) frame of the mother**, defined from the mother's *actual* position ``r`` and
  velocity ``v`` (osculating): ``x = r / |r|`` radial outward, ``z = (r x v) / |r x v|`` orbit
  normal, ``y = z x x`` (along track for a circular orbit). It rotates with
  ``omega_f = (r x v) / |r|^2`` (the rate of the radial direction; the small rotation about ``x``
  that an out-of-plane force on the mother would add is not included). Hill velocities are the
  time derivatives of Hill positions seen in this rotating frame: ``C (v_rel - omega_f x rho)``.
* **Control-model coordinates** of a chain of ``n`` masses (``tetheropt``'s convention): the
  segment vector between consecutive masses (mass 0 = the mother) is
  ``r_j - r_{j-1} = -l_j (cos theta_j, sin theta_j)`` in the Hill ``(x, y)`` plane, lengths in
  units of ``L``, time ``nu = omega_s t`` so rates are ``d/dnu = (1/omega_s) d/dt``; the state is
  ``[theta_1..n, Lambda_1..n, theta'_1..n, Lambda'_1..n]``. The model is planar: here ``l_j`` and
  ``theta_j`` describe the in-plane projection of the segment; out-of-plane components are kept
  by the caller (:func:`hill_to_chain` ignores ``z``).
"""

from __future__ import annotations

import numpy as np


def rotation_x(angle: float) -> np.ndarray:
    """Active rotation by ``angle`` (rad) about ``X``."""
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def rotation_z(angle: float) -> np.ndarray:
    """Active rotation by ``angle`` (rad) about ``Z``."""
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def circular_orbit_state(
    radius_m: float, rate: float, longitude: float, inclination: float = 0.0, node: float = 0.0
) -> tuple[np.ndarray, np.ndarray]:
    """ECI position (m) and velocity (m/s) on a circular orbit.

    The orbit plane is the mother's plane rotated by ``inclination`` (rad) about its ascending
    node at longitude ``node`` (rad, from ``X``); the body's argument of latitude is
    ``longitude - node``, so for ``inclination = 0`` it is at angle ``longitude`` in the ``XY``
    plane. ``rate`` (rad/s) is the orbital rate, counter-clockwise about ``Z`` (prograde).
    """
    u = longitude - node
    rot = rotation_z(node) @ rotation_x(inclination)
    r = radius_m * rot @ np.array([np.cos(u), np.sin(u), 0.0])
    v = radius_m * rate * rot @ np.array([-np.sin(u), np.cos(u), 0.0])
    return r, v


def hill_frame(r: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(C, omega_f)`` of the mother's Hill frame: ``C`` has rows ``x, y, z`` (ECI components),
    so ``C @ a_eci`` gives Hill components; ``omega_f = (r x v) / |r|^2`` (rad/s, ECI)."""
    r = np.asarray(r, dtype=float)
    h = np.cross(r, v)
    ex = r / np.linalg.norm(r)
    ez = h / np.linalg.norm(h)
    ey = np.cross(ez, ex)
    return np.vstack([ex, ey, ez]), h / np.dot(r, r)


def eci_to_hill(
    r_m: np.ndarray, v_m: np.ndarray, rho: np.ndarray, rho_dot: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Hill position (m) and velocity (m/s) of points at ECI offsets ``rho`` (``..., 3``) with
    inertial relative velocities ``rho_dot`` from the mother at ``(r_m, v_m)``."""
    c, w = hill_frame(r_m, v_m)
    rho, rho_dot = np.asarray(rho, dtype=float), np.asarray(rho_dot, dtype=float)
    return rho @ c.T, (rho_dot - np.cross(w, rho)) @ c.T


def hill_to_eci(
    r_m: np.ndarray, v_m: np.ndarray, pos: np.ndarray, vel: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Inverse of :func:`eci_to_hill`: ECI offsets and inertial relative velocities."""
    c, w = hill_frame(r_m, v_m)
    rho = np.asarray(pos, dtype=float) @ c
    return rho, np.asarray(vel, dtype=float) @ c + np.cross(w, rho)


def chain_to_hill(x: np.ndarray, n: int, length_unit_m: float, omega: float) -> tuple[np.ndarray, np.ndarray]:
    """Hill positions (m) and velocities (m/s) of the ``n`` masses, shape ``(n, 3)`` (``z = 0``),
    from a control-model state ``x`` (``4 n``; lengths in ``L``, rates per ``nu = omega t``)."""
    x = np.asarray(x, dtype=float)
    if x.shape != (4 * n,):
        raise ValueError(f"a chain state of {n} segments has {4 * n} entries, got shape {x.shape}")
    th, lam, dth, dlam = x[:n], x[n : 2 * n], x[2 * n : 3 * n], x[3 * n :]
    e = np.column_stack([np.cos(th), np.sin(th), np.zeros(n)])
    e_perp = np.column_stack([-np.sin(th), np.cos(th), np.zeros(n)])
    seg = -length_unit_m * lam[:, None] * e
    dseg = -length_unit_m * omega * (dlam[:, None] * e + (lam * dth)[:, None] * e_perp)
    return np.cumsum(seg, axis=0), np.cumsum(dseg, axis=0)


def hill_to_chain(pos: np.ndarray, vel: np.ndarray, length_unit_m: float, omega: float) -> np.ndarray:
    """Control-model state ``[theta, Lambda, theta', Lambda']`` (``4 n``) from the Hill positions
    (m) and velocities (m/s) of the ``n`` masses, shape ``(n, 3)``; uses the in-plane parts only.

    ``theta_j = atan2(-s_y, -s_x)`` with ``s = r_j - r_{j-1}``; ``l_j = |(s_x, s_y)|``,
    ``dl_j/dt = (s . s') / l_j`` and ``dtheta_j/dt = (s_x s'_y - s_y s'_x) / l_j^2``.
    """
    pos, vel = np.asarray(pos, dtype=float), np.asarray(vel, dtype=float)
    zero = np.zeros((1, 3))
    s = np.diff(np.vstack([zero, pos]), axis=0)[:, :2]
    ds = np.diff(np.vstack([zero, vel]), axis=0)[:, :2]
    l2 = np.sum(s * s, axis=1)
    lam = np.sqrt(l2)
    theta = np.arctan2(-s[:, 1], -s[:, 0])
    dlam = np.sum(s * ds, axis=1) / lam
    dth = (s[:, 0] * ds[:, 1] - s[:, 1] * ds[:, 0]) / l2
    return np.concatenate([theta, lam / length_unit_m, dth / omega, dlam / (length_unit_m * omega)])
