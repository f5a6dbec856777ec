r"""Heat transfer: Stanton number and wall heat flux from the friction path.

Recovery temperature (same as the friction path)
------------------------------------------------
``T_r = T_e (1 + r (gamma-1)/2 M_e^2)`` with the turbulent recovery factor
``r = 0.89`` (:data:`~skinfriction.properties.RECOVERY_FACTOR_TURBULENT`, the
NASA TMR value, about ``Pr^(1/3)``): one ``T_r`` is used by Van Driest II, by
Eq. (3) (``T_w/T_r``) and by the heat flux.

Smooth wall: Reynolds analogy
-----------------------------
``St = s c_f/2`` with the **Reynolds analogy factor** ``s = 2 St/c_f``, a
parameter.  Default: the Colburn analogy ``s = Pr^(-2/3)`` (A. P. Colburn,
Trans. AIChE 29:174-210, 1933) with ``Pr = 0.71`` (the Prandtl number of the
Zhang-Duan-Choudhari DNS), ``s = 1.2566``.  ``St = q_w/(rho_e u_e c_p (T_r -
T_w))``; ``q_w > 0`` is heat flowing *into* the wall.

Rough wall: Dipprey-Sabersky
----------------------------
Dipprey & Sabersky (Int. J. Heat Mass Transfer 6:329-353, 1963), fully
rough sand-grain pipes, in the form quoted by Rohsenow, Hartnett & Cho,
*Handbook of Heat Transfer* (1998) (and implemented by the ``ht`` library as
``turbulent_Dipprey_Sabersky``): ``St = (f/8)/(1 + sqrt(f/8) [5.19 Re_k^0.2
Pr^0.44 - 8.48])`` with ``f/8 = c_f/2``.  Written as an analogy factor it
gives ``s_DS = 1/(1 + sqrt(c_f/2) (5.19 k_s+^0.2 Pr^0.44 - 8.48))``, applied
here with the rough-wall ``c_f^{o/r}`` of Eq. (3) and ``k_s+ = Re_k`` of
Eq. (2): ``St_r = s_r c_f^{o/r}/2``.  Heating then rises with roughness, but
less than friction (``s_r < s``), as Dipprey & Sabersky measured.

The correlation is for the fully rough regime; it does not reduce to the
smooth law as ``k_s -> 0``.  Choice made here (documented, not from a
source): ``s_r = s`` for ``k_s+ <= Re_k^c``, ``s_r = s_DS`` for ``k_s+ >= 70``
(fully rough, Nikuradse), and ``s_r`` linear in ``lg k_s+`` in between
(continuous).  Its declared ranges (Pr 1.2-5.94, incompressible) mean that for
air at high speed it is always flagged: a published rough-wall heating law for
air at these Mach numbers was not available here.

Blowing: Couette-type reduction with its own parameter
------------------------------------------------------
``St/St_0 = ln(1 + B_h)/B_h`` with ``B_h = F/St`` (blown ``St``), explicitly
``b_h0/(exp(b_h0) - 1)`` with ``b_h0 = F/St_0``, ``St_0`` the unblown (rough)
Stanton number: the same Couette-flow law as the friction (Kays & Crawford,
*Convective Heat and Mass Transfer*), with the heat-transfer blowing parameter
``B_h = F/St_0``.  The ``moyer-rindal`` option (lambda = 0.4) is the form that
Moyer & Rindal (NASA CR-1061, 1968) published for heat transfer.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .blowing import BlowingModel
from .validation import require_in_range, require_positive

__all__ = [
    "PRANDTL_AIR",
    "K_S_PLUS_FULLY_ROUGH",
    "colburn_factor",
    "REYNOLDS_ANALOGY_DEFAULT",
    "dipprey_sabersky_factor",
    "rough_analogy_factor",
    "heating_blowing_parameter",
    "blown_stanton_ratio",
    "wall_heat_flux",
]

PRANDTL_AIR: float = 0.71
"""Molecular Prandtl number of air used by default (as in the ZDC 2018 DNS)."""

K_S_PLUS_FULLY_ROUGH: float = 70.0
"""Onset of the fully rough regime, k_s+ ~ 70 (Nikuradse; Schlichting, Boundary-Layer Theory)."""


def colburn_factor(prandtl: float = PRANDTL_AIR) -> float:
    """Colburn (1933) Reynolds analogy factor ``s = 2 St/c_f = Pr^(-2/3)``."""
    pr = float(require_in_range("prandtl", prandtl, 0.1, 100.0))
    return pr ** (-2.0 / 3.0)


REYNOLDS_ANALOGY_DEFAULT: float = colburn_factor(PRANDTL_AIR)
"""Default ``s = 0.71^(-2/3) = 1.2566``."""


def dipprey_sabersky_factor(cf: ArrayLike, k_s_plus: ArrayLike, prandtl: float = PRANDTL_AIR) -> NDArray[np.float64]:
    """``s_DS = 2 St/c_f = 1/(1 + sqrt(c_f/2)(5.19 k_s+^0.2 Pr^0.44 - 8.48))`` (Dipprey & Sabersky 1963)."""
    cf = np.asarray(cf, dtype=float)
    kp = np.asarray(k_s_plus, dtype=float)
    g = 5.19 * kp**0.2 * prandtl**0.44
    return 1.0 / (1.0 + np.sqrt(0.5 * cf) * (g - 8.48))


def rough_analogy_factor(
    s_smooth: float,
    cf_rough: ArrayLike,
    k_s_plus: ArrayLike,
    *,
    re_k_crit: float,
    prandtl: float = PRANDTL_AIR,
) -> NDArray[np.float64]:
    """Rough-wall analogy factor ``s_r``: ``s`` below ``Re_k^c``, Dipprey-Sabersky above k_s+ = 70.

    Between the two, ``s_r`` is linear in ``lg k_s+`` from ``s`` at ``Re_k^c``
    to ``s_DS`` at 70 (evaluated with the local ``c_f^{o/r}``): continuous, a
    documented choice (see the module docstring).
    """
    kp = np.asarray(k_s_plus, dtype=float)
    cf_rough = np.asarray(cf_rough, dtype=float)
    crit = float(require_positive("re_k_crit", re_k_crit))
    full = max(K_S_PLUS_FULLY_ROUGH, crit)
    s_full = dipprey_sabersky_factor(cf_rough, np.maximum(kp, full), prandtl)
    with np.errstate(divide="ignore"):
        w = (np.log10(np.maximum(kp, crit)) - np.log10(crit)) / max(np.log10(full / crit), 1e-300)
    w = np.clip(w, 0.0, 1.0)
    return np.where(kp <= crit, s_smooth, (1.0 - w) * s_smooth + w * s_full)


def heating_blowing_parameter(f_rate: ArrayLike, st0: ArrayLike) -> NDArray[np.float64]:
    """Heat-transfer blowing parameter ``B_h0 = F/St_0`` (unblown Stanton number)."""
    return np.asarray(f_rate, dtype=float) / np.asarray(st0, dtype=float)


def blown_stanton_ratio(model: BlowingModel, b_h0: ArrayLike) -> NDArray[np.float64]:
    """``St/St_0`` of the Couette-type law ``ln(1+B_h)/B_h``, ``B_h = F/St`` (explicit in ``b_h0``).

    The blowing law's ``ratio(b)`` solves ``phi = L(b/phi)`` for ``L(B) =
    ln(1 + 2 lam B)/(2 lam B)``; with ``B_h = F/St`` and ``b = F/St_0`` the
    heat-transfer law has exactly the same form, so the same model applies.
    """
    return model.ratio(b_h0)


def wall_heat_flux(st: ArrayLike, rho_e: ArrayLike, u_e: ArrayLike, c_p: float, t_r: ArrayLike,
                   t_w: ArrayLike) -> NDArray[np.float64]:
    """``q_w = St rho_e u_e c_p (T_r - T_w)`` [W/m^2], positive into the wall."""
    return (np.asarray(st) * np.asarray(rho_e) * np.asarray(u_e) * c_p
            * (np.asarray(t_r) - np.asarray(t_w)))
