r"""Rough-wall skin friction: the note's Eq. (3) closed with its Eq. (2).

Eq. (3) (the note's fit to Fig. 27 of Goddard, "Effect of uniformly
distributed roughness on turbulent skin-friction drag at supersonic speeds",
JPL, 1959), for ``Re_k > Re_k^c``:

.. math::

    \frac{c_f^{o/r}}{c_f^{o/o}} = 1 + a\,(\lg Re_k - \lg Re_k^c), \qquad
    a = 0.889\,[0.365\,(T_w/T_r) + 0.635],

and ratio 1 below ``Re_k^c``.  The bracket equals 1 for an adiabatic wall
(0.365 + 0.635 = 1), a useful check on the OCR'd digits.

Eq. (2): ``Re_k = u_tau k_s / nu_w`` with ``u_tau = u_e sqrt((c_f^{o/r}/2)
(rho_e/rho_w))``.  ``u_tau`` is built from the *rough-wall* coefficient, so
the relation is implicit.

Local, not averaged
-------------------
``u_tau`` is the local friction velocity, so ``c_f`` in Eqs. (2)-(3) is taken
as the **local** coefficient (the note does not say; this is our decision).

Reduction to one scalar equation
--------------------------------
With ``R = c_f^{o/r}/c_f^{o/o}`` and ``Re_k0`` the value of Eq. (2) evaluated
with the smooth ``c_f^{o/o}``, Eq. (2) gives ``Re_k = Re_k0 sqrt(R)`` exactly,
so Eq. (3) becomes, with ``c = lg Re_k0 - lg Re_k^c``,

.. math::  g(R) = R - 1 - a c - \tfrac{a}{2}\lg R = 0 .

Existence and uniqueness (proof)
--------------------------------
``g'(R) = 1 - a/(2 R \ln 10)`` and ``g''(R) = a/(2 R^2 \ln 10) > 0``: g is
strictly convex on ``R > 0`` and ``g(R) -> +inf``.

* ``c > 0`` (rough): ``g(1) = -a c < 0``.  A strictly convex function that
  is negative at ``R = 1`` and tends to ``+inf`` has exactly one zero on
  ``(1, inf)``: if ``1 < R_1 < R_2`` were both zeros, writing ``R_1 = lam*1 +
  (1-lam) R_2`` (``0 < lam < 1``), convexity would give ``0 = g(R_1) <= lam
  g(1) + (1-lam) g(R_2) = lam g(1) < 0``, a contradiction.  At that zero g
  crosses upwards (``g' > 0``).  The bracket ``[1, R_hi]`` with ``g(R_hi) > 0``
  therefore contains the unique root, and Newton's method started at ``R_hi``
  decreases monotonically onto it (convex, increasing); we still keep the
  bracket and fall back to bisection if a step ever leaves it.
* ``c <= 0`` (hydraulically smooth): ``R = 1`` is consistent (then ``Re_k =
  Re_k0 <= Re_k^c``).  It is the only solution when ``a < 2 ln 10``
  (``g' > 0`` on ``R >= 1``), i.e. for ``T_w/T_r < 12.4`` -- far beyond any
  data behind Eq. (3).  Hotter *rough* walls are rejected with a ValueError
  (a smooth wall, ``Re_k0 = 0``, is not affected).

Critical roughness Reynolds number
----------------------------------
The surviving text does not give ``Re_k^c``.  It is therefore an explicit,
required argument here; the package default
:data:`RE_K_CRIT_DEFAULT` ``= 5`` is the Nikuradse/Schlichting hydraulically
smooth limit ``k_s^+ = u_tau k_s/nu_w ~ 5`` (Schlichting, *Boundary-Layer
Theory*, ch. on rough walls), which has the same definition as the note's
``Re_k``.  It is a documented stand-in, not the note's value.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .validation import require_nonnegative, require_positive

__all__ = [
    "RE_K_CRIT_DEFAULT",
    "EQ3_SLOPE",
    "RoughnessSolution",
    "eq3_slope",
    "eq3_ratio",
    "roughness_reynolds",
    "solve_roughness_ratio",
]

LN10 = float(np.log(10.0))

RE_K_CRIT_DEFAULT: float = 5.0
"""Default Re_k^c: Nikuradse/Schlichting hydraulically-smooth limit k_s+ ~ 5."""

EQ3_SLOPE: float = 0.889
EQ3_TW_WEIGHT: float = 0.365
EQ3_CONST: float = 0.635

_TOL = 1e-15
_MAX_ITER = 100


def eq3_slope(t_w_over_t_r: ArrayLike) -> NDArray[np.float64]:
    """Slope ``a = 0.889 [0.365 T_w/T_r + 0.635]`` of Eq. (3) per decade of Re_k."""
    ratio = require_positive("t_w/t_r", t_w_over_t_r)
    return EQ3_SLOPE * (EQ3_TW_WEIGHT * ratio + EQ3_CONST)


def eq3_ratio(
    re_k: ArrayLike, t_w_over_t_r: ArrayLike, *, re_k_crit: float
) -> NDArray[np.float64]:
    """Right-hand side of Eq. (3): ``c_f^{o/r}/c_f^{o/o}`` for a *given* Re_k.

    Returns 1 where ``Re_k <= Re_k^c`` (and for ``Re_k = 0``, smooth wall).
    """
    re_k = require_nonnegative("re_k", re_k)
    crit = float(require_positive("re_k_crit", re_k_crit))
    a = eq3_slope(t_w_over_t_r)
    with np.errstate(divide="ignore"):
        excess = np.log10(np.maximum(re_k, np.finfo(float).tiny)) - np.log10(crit)
    return np.where(re_k > crit, 1.0 + a * excess, 1.0)


def roughness_reynolds(
    cf: ArrayLike,
    u_e: ArrayLike,
    k_s: ArrayLike,
    rho_e: ArrayLike,
    rho_w: ArrayLike,
    mu_w: ArrayLike,
) -> NDArray[np.float64]:
    """Eq. (2): ``Re_k = u_tau k_s / nu_w`` with ``u_tau = u_e sqrt((cf/2)(rho_e/rho_w))``.

    SI inputs: u_e [m/s], k_s [m], densities [kg/m^3], mu_w [Pa s].
    """
    cf = np.asarray(cf, dtype=float)
    u_tau = np.asarray(u_e, dtype=float) * np.sqrt(0.5 * cf * np.asarray(rho_e) / np.asarray(rho_w))
    nu_w = np.asarray(mu_w, dtype=float) / np.asarray(rho_w, dtype=float)
    return u_tau * np.asarray(k_s, dtype=float) / nu_w


@dataclass(frozen=True)
class RoughnessSolution:
    """Solution of Eqs. (2)-(3) at each point.

    ratio : c_f^{o/r}/c_f^{o/o}
    re_k : roughness Reynolds number from Eq. (2) with the rough-wall c_f
    re_k_smooth : Eq. (2) evaluated with the smooth c_f (``Re_k0``)
    iterations : Newton/bisection iterations used (0 where ratio = 1)
    """

    ratio: NDArray[np.float64]
    re_k: NDArray[np.float64]
    re_k_smooth: NDArray[np.float64]
    iterations: NDArray[np.int64]


def _g(r: NDArray[np.float64], a: NDArray[np.float64], c: NDArray[np.float64]) -> NDArray[np.float64]:
    return r - 1.0 - a * c - 0.5 * a * np.log10(r)


def solve_roughness_ratio(
    re_k_smooth: ArrayLike, t_w_over_t_r: ArrayLike, *, re_k_crit: float
) -> RoughnessSolution:
    """Solve the implicit Eq. (2)-(3) system for the roughness ratio, vectorised.

    Parameters
    ----------
    re_k_smooth : ``Re_k0``, Eq. (2) evaluated with the smooth-wall local c_f.
    t_w_over_t_r : wall-to-recovery temperature ratio.
    re_k_crit : critical roughness Reynolds number ``Re_k^c`` (required; the
        package default is :data:`RE_K_CRIT_DEFAULT`).

    Safeguarded Newton on ``g(R)`` inside the bracket ``[1, R_hi]``; converges
    to ``|dR| <= 1e-15 R`` (a handful of iterations).  See the module
    docstring for the uniqueness proof.
    """
    re_k0 = require_nonnegative("re_k", re_k_smooth)
    crit = float(require_positive("re_k_crit", re_k_crit))
    re_k0, tw_tr = np.broadcast_arrays(re_k0, np.asarray(t_w_over_t_r, dtype=float))
    a = eq3_slope(tw_tr)
    with np.errstate(divide="ignore"):
        c = np.log10(np.maximum(re_k0, np.finfo(float).tiny)) - np.log10(crit)
    rough = re_k0 > crit
    # A smooth wall (Re_k0 = 0, k_s = 0) needs no Eq. (3) at all, however hot it is.
    if np.any((re_k0 > 0.0) & ~rough & (a >= 2.0 * LN10)):
        raise ValueError(
            "t_w [K] is too high relative to the recovery temperature for Eq. (3) on a rough "
            "wall: T_w/T_r >= 12.4 makes the roughness relation non-unique (k_s > 0)"
        )

    ratio = np.ones_like(a)
    iterations = np.zeros(a.shape, dtype=np.int64)
    if np.any(rough):
        a_r, c_r = a[rough], c[rough]
        lo = np.ones_like(a_r)
        hi = 1.0 + a_r * c_r + a_r
        while np.any(_g(hi, a_r, c_r) <= 0.0):  # expand until the bracket is valid
            hi = np.where(_g(hi, a_r, c_r) <= 0.0, 2.0 * hi, hi)
        r = hi.copy()
        its = np.zeros(a_r.shape, dtype=np.int64)
        active = np.ones(a_r.shape, dtype=bool)
        for _ in range(_MAX_ITER):
            if not np.any(active):
                break
            g = _g(r, a_r, c_r)
            dg = 1.0 - a_r / (2.0 * LN10 * r)  # > 0 at and right of the root
            newton = g / dg
            done = np.abs(newton) <= _TOL * r
            lo = np.where(active & (g < 0.0), r, lo)
            hi = np.where(active & (g > 0.0), r, hi)
            step = r - newton
            inside = (step > lo) & (step < hi) & np.isfinite(step)
            r_new = np.where(inside, step, 0.5 * (lo + hi))
            r = np.where(active & ~done, r_new, r)
            its = its + active
            active &= ~done
        if np.any(active):  # pragma: no cover - safeguarded Newton always converges
            raise RuntimeError("roughness iteration did not converge")
        ratio[rough] = r
        iterations[rough] = its
    return RoughnessSolution(
        ratio=ratio, re_k=re_k0 * np.sqrt(ratio), re_k_smooth=re_k0, iterations=iterations
    )
