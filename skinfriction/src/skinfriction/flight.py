r"""Flight conditions and geometry: the boundary-layer edge state at a flight point.

Free stream
-----------
:func:`free_stream_at_altitude` takes the static state from the **US Standard
Atmosphere 1976** as implemented by the maintained ``fluids`` library
(:class:`fluids.atmosphere.ATMOSPHERE_1976`, C. Bell; valid from -610 m to
86 km, outside of which it is an error here); :func:`free_stream` takes
free-stream values typed in.  Both give a :class:`FreeStream` (M, T, p).

Geometry: what "edge" means
---------------------------
* :class:`FlatPlate` at zero incidence: no shock (the weak leading-edge shock
  and viscous interaction are neglected), so the **edge state is the free
  stream**.  ``x`` is measured from the leading edge, taken as the turbulent
  origin (fully turbulent from the leading edge, as in the Karman-Schoenherr
  plate average).
* :class:`SharpCone` at zero incidence: the edge state is the inviscid
  **conical (Taylor-Maccoll) flow on the cone surface** behind the attached
  conical shock, computed here by integrating the Taylor-Maccoll equation with
  SciPy (:func:`taylor_maccoll`) -- constant along the cone, so the flat-plate
  laws apply with edge = cone-surface state.  ``x`` is measured along a
  generator from the apex.  A detached shock (cone too blunt for the Mach
  number) is an error.

Turbulent Mangler-type transformation (cone)
--------------------------------------------
The axisymmetric momentum-integral equation ``d(r theta)/dx = r c_f/2`` with
``r = x sin(theta_c)`` and a power-law friction ``c_f/2 = C Re_theta^{-m}``
gives ``theta ~ x^{1/(1+m)}`` on both bodies and
``c_f,cone(x) = c_f,plate(x) (2 + m)^{m/(1+m)}``, i.e. the cone at ``Re_x``
equals the plate at ``Re_x/(2 + m)`` (derived here; for laminar flow, ``m =
1``, it gives Mangler's factor sqrt(3): W. Mangler, 1948, as a check).  The
turbulent value uses ``m = 1/4`` (the Blasius / 1/7-power-law friction law,
``c_f/2 = 0.0128 Re_theta^{-1/4}``, Schlichting, *Boundary-Layer Theory*):
``Re_x/2.25``, a local cone/plate ratio ``2.25^{0.2} = 1.176`` at equal
``Re_x``.  The same factor is used for the Stanton number (Reynolds analogy).
Averages over the cone are area-weighted (``dA ~ x dx``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Protocol

import numpy as np
from numpy.typing import NDArray
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

from .properties import GAMMA_AIR, R_AIR, require_mach
from .validation import require_in_range, require_positive

__all__ = [
    "ALTITUDE_RANGE_M",
    "CONE_M",
    "FreeStream",
    "EdgeState",
    "Geometry",
    "FlatPlate",
    "SharpCone",
    "GEOMETRIES",
    "get_geometry",
    "free_stream",
    "free_stream_at_altitude",
    "taylor_maccoll",
    "oblique_shock",
]

ALTITUDE_RANGE_M: tuple[float, float] = (-610.0, 86_000.0)
"""Validity of ``fluids.atmosphere.ATMOSPHERE_1976`` (its documentation) [m]."""

CONE_M: float = 0.25
"""Exponent m of ``c_f/2 ~ Re_theta^-m`` used by the turbulent cone transformation."""


@dataclass(frozen=True)
class FreeStream:
    """Free-stream (flight) state: Mach [-], static temperature [K], static pressure [Pa]."""

    mach: float
    t_K: float
    p_Pa: float
    altitude_m: float = math.nan
    gamma: float = GAMMA_AIR
    gas_constant: float = R_AIR

    @property
    def velocity_m_s(self) -> float:
        """Flight speed ``M sqrt(gamma R T)`` [m/s]."""
        return self.mach * math.sqrt(self.gamma * self.gas_constant * self.t_K)

    @property
    def rho_kg_m3(self) -> float:
        """Free-stream density ``p/(R T)`` [kg/m^3]."""
        return self.p_Pa / (self.gas_constant * self.t_K)

    @property
    def t_total_K(self) -> float:
        """Total (stagnation) temperature ``T (1 + (gamma-1)/2 M^2)`` [K]."""
        return self.t_K * (1.0 + 0.5 * (self.gamma - 1.0) * self.mach**2)


def free_stream(mach: float, t_K: float, p_Pa: float, *, gamma: float = GAMMA_AIR,
                gas_constant: float = R_AIR) -> FreeStream:
    """Free stream from typed-in values (validated, errors name the input)."""
    m = float(require_mach(mach))
    t = float(require_positive("t_inf", t_K, "K"))
    p = float(require_positive("p_inf", p_Pa, "Pa"))
    return FreeStream(m, t, p, math.nan, float(gamma), float(gas_constant))


def free_stream_at_altitude(altitude_m: float, mach: float, *, d_t_K: float = 0.0) -> FreeStream:
    """Free stream at geometric ``altitude_m`` from the US Standard Atmosphere 1976 (``fluids``).

    ``d_t_K`` shifts the temperature (hot/cold day) as ``ATMOSPHERE_1976(Z, dT)`` does.
    """
    from fluids.atmosphere import ATMOSPHERE_1976

    z = float(require_in_range("altitude", altitude_m * 1e-3, ALTITUDE_RANGE_M[0] * 1e-3,
                               ALTITUDE_RANGE_M[1] * 1e-3, "km",
                               why="validity of the US Standard Atmosphere 1976 model"))
    m = float(require_mach(mach))
    atm = ATMOSPHERE_1976(z * 1e3, dT=float(d_t_K))
    return FreeStream(m, float(atm.T), float(atm.P), z * 1e3)


@dataclass(frozen=True)
class EdgeState:
    """Boundary-layer edge state on the body: Mach [-], T [K], p [Pa] (+ shock angle [deg])."""

    mach: float
    t_K: float
    p_Pa: float
    shock_angle_deg: float = math.nan


class Geometry(Protocol):
    """A body: gives the edge state and the Re_x factor of the flat-plate laws."""

    name: str

    def edge(self, fs: FreeStream) -> EdgeState:
        """Edge state for free stream ``fs``."""
        ...

    @property
    def re_x_factor(self) -> float:
        """The local laws are evaluated at ``re_x_factor * Re_x`` (1 for a plate)."""
        ...

    @property
    def area_weight_power(self) -> int:
        """Averages use ``dA ~ x^p dx``: 0 for a plate, 1 for a cone."""
        ...


@dataclass(frozen=True)
class FlatPlate:
    """Flat plate at zero incidence: edge = free stream."""

    name: str = "flat-plate"

    def edge(self, fs: FreeStream) -> EdgeState:
        return EdgeState(fs.mach, fs.t_K, fs.p_Pa)

    @property
    def re_x_factor(self) -> float:
        return 1.0

    @property
    def area_weight_power(self) -> int:
        return 0


@dataclass(frozen=True)
class SharpCone:
    """Sharp cone at zero incidence, half angle [deg]: Taylor-Maccoll edge, Re_x/(2 + m)."""

    half_angle_deg: float = 10.0
    name: str = "sharp-cone"

    def __post_init__(self) -> None:
        require_in_range("cone half angle", self.half_angle_deg, 1e-3, 60.0, "deg")

    def edge(self, fs: FreeStream) -> EdgeState:
        sol = taylor_maccoll(fs.mach, self.half_angle_deg, fs.gamma)
        return EdgeState(sol["mach_c"], fs.t_K * sol["t_c_over_t_inf"],
                         fs.p_Pa * sol["p_c_over_p_inf"], sol["shock_angle_deg"])

    @property
    def re_x_factor(self) -> float:
        return 1.0 / (2.0 + CONE_M)

    @property
    def area_weight_power(self) -> int:
        return 1


GEOMETRIES = ("flat-plate", "sharp-cone")


def get_geometry(name: str, half_angle_deg: float | None = None) -> Geometry:
    """``flat-plate`` or ``sharp-cone`` (needs ``half_angle_deg``)."""
    if name == "flat-plate":
        return FlatPlate()
    if name == "sharp-cone":
        if half_angle_deg is None:
            raise ValueError("geometry sharp-cone needs the cone half angle [deg]")
        return SharpCone(float(half_angle_deg))
    raise ValueError(f"geometry must be one of {', '.join(GEOMETRIES)} (got {name!r})")


def oblique_shock(mach: float, beta: float, gamma: float = GAMMA_AIR) -> dict[str, float]:
    """Oblique shock at wave angle ``beta`` [rad]: deflection [rad], M2, p2/p1, T2/T1."""
    mn1 = mach * math.sin(beta)
    if mn1 <= 1.0:
        raise ValueError("oblique shock needs M sin(beta) > 1")
    p21 = 1.0 + 2.0 * gamma / (gamma + 1.0) * (mn1**2 - 1.0)
    r21 = (gamma + 1.0) * mn1**2 / ((gamma - 1.0) * mn1**2 + 2.0)
    t21 = p21 / r21
    mn2 = math.sqrt((1.0 + 0.5 * (gamma - 1.0) * mn1**2) / (gamma * mn1**2 - 0.5 * (gamma - 1.0)))
    tan_d = 2.0 / math.tan(beta) * (mn1**2 - 1.0) / (mach**2 * (gamma + math.cos(2 * beta)) + 2.0)
    delta = math.atan(tan_d)
    return {"delta": delta, "mach2": mn2 / math.sin(beta - delta), "p21": p21, "t21": t21}


def _cone_angle(mach: float, beta: float, gamma: float) -> tuple[float, float]:
    """Integrate Taylor-Maccoll from the shock at ``beta`` to V_theta = 0: (theta_c, V_r')."""
    sh = oblique_shock(mach, beta, gamma)
    m2 = sh["mach2"]
    v2 = (2.0 / ((gamma - 1.0) * m2**2) + 1.0) ** -0.5  # V / V_max behind the shock
    vr, vt = v2 * math.cos(beta - sh["delta"]), -v2 * math.sin(beta - sh["delta"])

    def rhs(theta: float, y: NDArray[np.float64]) -> list[float]:
        u, w = y
        a = 0.5 * (gamma - 1.0) * (1.0 - u * u - w * w)
        dw = (w * w * u - a * (2.0 * u + w / math.tan(theta))) / (a - w * w)
        return [w, dw]

    def hit(theta: float, y: NDArray[np.float64]) -> float:
        return y[1]

    def sonic(theta: float, y: NDArray[np.float64]) -> float:  # singular point of the ODE
        u, w = y
        return 0.5 * (gamma - 1.0) * (1.0 - u * u - w * w) - w * w

    hit.terminal = True  # type: ignore[attr-defined]
    sonic.terminal = True  # type: ignore[attr-defined]
    sol = solve_ivp(rhs, (beta, 1e-6), [vr, vt], events=(hit, sonic), rtol=1e-11, atol=1e-13,
                    max_step=beta / 50.0)
    if sol.t_events[1].size:
        return math.nan, math.nan  # sonic singularity: no conical flow reaching a cone surface
    if not sol.t_events[0].size:
        return 0.0, vr  # V_theta stays < 0 down to 1e-6 rad: a cone thinner than that
    return float(sol.t_events[0][0]), float(sol.y_events[0][0][0])


def taylor_maccoll(mach: float, half_angle_deg: float, gamma: float = GAMMA_AIR) -> dict[str, float]:
    """Inviscid conical flow on a sharp cone (attached shock, weak solution).

    Returns ``shock_angle_deg``, ``mach_c`` (cone surface), ``p_c_over_p_inf``,
    ``t_c_over_t_inf``.  Method: for a trial shock angle the oblique-shock state
    starts the Taylor-Maccoll ODE, integrated (``solve_ivp``, rtol 1e-11)
    towards the axis until ``V_theta = 0``, which defines the cone angle; the
    shock angle is found by ``brentq``.  The surface state follows from the
    constant total temperature and the isentropic compression behind the shock
    (J. D. Anderson, *Modern Compressible Flow*, ch. 10).
    """
    mach = float(require_mach(mach))
    if mach <= 1.0:
        raise ValueError(f"mach = {mach:g}: a sharp cone needs a supersonic free stream (mach > 1)")
    theta_c = math.radians(float(require_in_range("cone half angle", half_angle_deg, 1e-3, 60.0, "deg")))
    mu = math.asin(1.0 / mach)
    lo = mu * (1.0 + 1e-9) + 1e-9
    betas = lo + (math.radians(89.0) - lo) * np.linspace(0.0, 1.0, 160) ** 2  # dense near mu
    t_lo, _ = _cone_angle(mach, lo, gamma)
    if t_lo >= theta_c:
        raise ValueError(
            f"cone half angle {half_angle_deg:g} deg is too small to resolve at mach {mach:g} "
            f"(below {math.degrees(t_lo):.2g} deg): use the flat-plate geometry"
        )
    prev_b, prev_t, hi = lo, t_lo, None
    for b in betas[1:]:
        t, _ = _cone_angle(mach, float(b), gamma)
        if not math.isfinite(t):
            break
        if t >= theta_c:
            hi = float(b)
            break
        if t < prev_t:  # past the maximum cone angle: detached
            break
        prev_b, prev_t = float(b), t
    if hi is None:
        raise ValueError(
            f"cone half angle {half_angle_deg:g} deg is too large for mach {mach:g}: the shock "
            "detaches (no attached conical flow)"
        )
    beta = brentq(lambda b: _cone_angle(mach, b, gamma)[0] - theta_c, prev_b, hi, xtol=1e-13)
    _, vc = _cone_angle(mach, beta, gamma)
    mc = math.sqrt(2.0 / (gamma - 1.0) * vc**2 / (1.0 - vc**2))
    sh = oblique_shock(mach, beta, gamma)
    m2 = sh["mach2"]
    g1 = 0.5 * (gamma - 1.0)
    p_c = sh["p21"] * ((1.0 + g1 * m2**2) / (1.0 + g1 * mc**2)) ** (gamma / (gamma - 1.0))
    t_c = (1.0 + g1 * mach**2) / (1.0 + g1 * mc**2)
    return {"shock_angle_deg": math.degrees(beta), "mach_c": mc, "p_c_over_p_inf": p_c,
            "t_c_over_t_inf": t_c}
