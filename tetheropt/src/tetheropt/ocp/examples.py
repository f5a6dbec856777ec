"""Classic optimal control problems with published optima: a correctness suite for the transcription.

Every problem is written with the same public API as the tether rendezvous
(:class:`~tetheropt.ocp.OptimalControlProblem`, :class:`~tetheropt.mesh.Mesh`,
:class:`~tetheropt.transcription.Guess`, :class:`~tetheropt.transcription.Transcription`), and
carries the value it is checked against, where that value comes from, and the relative
tolerance the tests assert (chosen from what the reference and the discretisation can support,
stated per problem). :func:`run_problem` solves one and returns value, reference, relative
error, nodes, iterations and times; ``benchmarks/bench_classic.py`` prints them as a table.

=================  ==============================================  =====================
name               quantity and reference                          source
=================  ==============================================  =====================
``bryson_denham``  J* = 4 / (9 l) = 4 for l = 1/9                  Bryson, Denham & Dreyfus (1963); Bryson & Ho (1975) Sec. 3.11
``brachistochrone`` tf* of the cycloid through (10, -5) (closed form)  Bernoulli (1696); cycloid solved here to 1e-15
``lq``             J* = tanh(T) / 2, x, u and costate in closed form  analytic (Riccati)
``hypersensitive`` J* = V(1) + W(1.5) for tf -> oo (closed form)    Rao & Mease (2000)
``goddard``        h(tf)* = 18550.872 ft                           Betts (2010) Sec. 4.14
``orbit_raising``  tf* = 3.32 to reach r = 1.525                   Bryson & Ho (1975) Sec. 2.5
=================  ==============================================  =====================
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Callable, Optional

import casadi as ca
import numpy as np
from scipy.optimize import brentq

from .mesh import Mesh
from .problem import OptimalControlProblem
from .transcription import Guess, OCPSolution, Transcription

Value = Callable[[OCPSolution], float]


@dataclass(frozen=True)
class ClassicProblem:
    """A problem, a suggested mesh and guess, and the published value it must reproduce.

    ``value`` extracts the compared quantity from a solution (the cost, or the final time, or
    the final altitude); ``tolerance`` is the relative error the tests assert; ``notes`` says
    why that tolerance (and the mesh) were chosen.
    """

    name: str
    title: str
    ocp: OptimalControlProblem
    mesh: Mesh
    guess: Guess
    reference: float
    quantity: str
    source: str
    tolerance: float
    value: Value
    notes: str = ""
    ipopt: dict = field(default_factory=dict)
    exact: dict = field(default_factory=dict, repr=False)  # analytic histories, where known

    def transcription(self, mesh: Optional[Mesh] = None, ipopt: Optional[dict] = None) -> Transcription:
        return Transcription(self.ocp, mesh or self.mesh, {**self.ipopt, **(ipopt or {})})

    def solve(self, mesh: Optional[Mesh] = None, ipopt: Optional[dict] = None) -> OCPSolution:
        return self.transcription(mesh, ipopt).solve(self.guess)


def linear_guess(
    t0: float, tf: float, x0: list[float], xf: list[float], u0: list[float], uf: Optional[list[float]] = None
) -> Guess:
    """Straight lines from ``x0`` to ``xf`` and from ``u0`` to ``uf`` over ``[t0, tf]``."""
    xa, xb = np.asarray(x0, float)[:, None], np.asarray(xf, float)[:, None]
    ua = np.asarray(u0, float)[:, None]
    ub = ua if uf is None else np.asarray(uf, float)[:, None]

    def frac(t: np.ndarray) -> np.ndarray:
        return np.clip((np.asarray(t, float) - t0) / (tf - t0), 0.0, 1.0)[None, :]

    return Guess(x=lambda t: xa + (xb - xa) * frac(t), u=lambda t: ua + (ub - ua) * frac(t), tf=tf)


def cost(sol: OCPSolution) -> float:
    return float(sol.cost)


def final_time(sol: OCPSolution) -> float:
    return float(sol.tf)


# ---------------------------------------------------------------------------------------------
def bryson_denham(l: float = 1.0 / 9.0) -> ClassicProblem:
    """Bryson-Denham: minimise J = 1/2 int_0^1 u^2 dt, x'' = u, x(0) = x(1) = 0,
    x'(0) = -x'(1) = 1, state constraint x <= l.

    Source: Bryson, Denham & Dreyfus, AIAA J. 1(11) 1963; Bryson & Ho, *Applied Optimal
    Control* (1975), Sec. 3.11. For l <= 1/6 the optimum has a boundary arc on
    [3 l, 1 - 3 l] and J* = 4 / (9 l) (= 4 for l = 1/9). The control has corners at the arc's
    ends, so the accuracy of a polynomial method depends on where the mesh breaks fall: the
    suggested mesh (8 LGL intervals of degree 6) does *not* put a break at 1/3 or 2/3.
    """
    ocp = OptimalControlProblem(
        n_x=2,
        n_u=1,
        dynamics=lambda x, u, p, t: ca.vertcat(x[1], u[0]),
        running_cost=lambda x, u, p, t: 0.5 * u[0] ** 2,
        t0=0.0,
        tf=1.0,
        x_ub=[l, np.inf],
        x0_lb=[0.0, 1.0],
        x0_ub=[0.0, 1.0],
        xf_lb=[0.0, -1.0],
        xf_ub=[0.0, -1.0],
        state_names=["x", "v"],
        control_names=["u"],
    )
    return ClassicProblem(
        name="bryson_denham",
        title="Bryson-Denham (x <= 1/9)",
        ocp=ocp,
        mesh=Mesh.uniform(8, 6, "lgl"),
        guess=linear_guess(0.0, 1.0, [0.0, 1.0], [0.0, -1.0], [0.0]),
        reference=4.0 / (9.0 * l),
        quantity="J",
        source="Bryson, Denham & Dreyfus (1963); Bryson & Ho (1975) Sec. 3.11: J* = 4/(9 l)",
        tolerance=5e-4,
        value=cost,
        notes="corners of u at t = 1/3, 2/3 fall inside intervals: algebraic, not spectral, convergence",
    )


# ---------------------------------------------------------------------------------------------
BRACHISTOCHRONE_G = 9.80665


def cycloid_time(dx: float, drop: float, g: float = BRACHISTOCHRONE_G) -> float:
    """Descent time along the cycloid from rest through a point ``dx`` across, ``drop`` below.

    The cycloid ``x = R (phi - sin phi)``, ``y = -R (1 - cos phi)`` reaches the point at the
    root ``phi_f`` of ``(phi - sin phi) / (1 - cos phi) = dx / drop`` in ``(0, 2 pi)``; the time
    is ``phi_f sqrt(R / g)`` with ``R = drop / (1 - cos phi_f)``.
    """
    ratio = dx / drop
    phi = brentq(lambda p: (p - math.sin(p)) - ratio * (1.0 - math.cos(p)), 1e-3, 2.0 * math.pi - 1e-9, xtol=1e-15)
    radius = drop / (1.0 - math.cos(phi))
    return phi * math.sqrt(radius / g)


def brachistochrone(dx: float = 10.0, drop: float = 5.0) -> ClassicProblem:
    """Brachistochrone: minimum time from rest at (0, 10) to (dx, 10 - drop) under gravity.

    x' = v sin(theta), y' = -v cos(theta), v' = g cos(theta), theta the angle from the
    downward vertical (the form used in Dymos' example, so the two can be compared). Source:
    Johann Bernoulli (1696); the optimum is the cycloid, whose time :func:`cycloid_time`
    computes in closed form (one scalar root, to 1e-15). The solution is smooth, so one LGL
    interval converges spectrally.
    """
    y0 = 10.0
    ocp = OptimalControlProblem(
        n_x=3,
        n_u=1,
        dynamics=lambda x, u, p, t: ca.vertcat(
            x[2] * ca.sin(u[0]), -x[2] * ca.cos(u[0]), BRACHISTOCHRONE_G * ca.cos(u[0])
        ),
        endpoint_cost=lambda x0, xf, p, t0, tf: tf,
        t0=0.0,
        tf=None,
        tf_bounds=(0.5, 10.0),
        x_lb=[0.0, 0.0, 0.0],
        x_ub=[dx, y0, 100.0],
        u_lb=[0.0],
        u_ub=[math.pi],
        x0_lb=[0.0, y0, 0.0],
        x0_ub=[0.0, y0, 0.0],
        xf_lb=[dx, y0 - drop, 0.0],
        xf_ub=[dx, y0 - drop, 100.0],
        state_names=["x", "y", "v"],
        control_names=["theta"],
    )
    return ClassicProblem(
        name="brachistochrone",
        title="Brachistochrone (10 m across, 5 m down)",
        ocp=ocp,
        mesh=Mesh.uniform(1, 30, "lgl"),
        guess=linear_guess(0.0, 2.0, [0.0, y0, 0.0], [dx, y0 - drop, 9.9], [0.05], [1.75]),
        reference=cycloid_time(dx, drop),
        quantity="tf",
        source="Bernoulli (1696): the cycloid; closed-form time computed by cycloid_time()",
        tolerance=1e-8,
        value=final_time,
        notes="smooth optimum: spectral convergence on one interval",
    )


# ---------------------------------------------------------------------------------------------
def lq(horizon: float = 5.0) -> ClassicProblem:
    """Scalar linear-quadratic problem with closed-form optimum and costate.

    minimise J = 1/2 int_0^T (x^2 + u^2) dt, x' = u, x(0) = 1, x(T) free. The Riccati
    solution gives x = cosh(T - t) / cosh T, u = -sinh(T - t) / cosh T, costate
    lambda = -u, and J* = tanh(T) / 2 (any textbook, e.g. Bryson & Ho 1975, Ch. 5). Solved
    on one LGR interval, so the costate estimate from the defect multipliers is checked too.
    """
    T = float(horizon)
    ocp = OptimalControlProblem(
        n_x=1,
        n_u=1,
        dynamics=lambda x, u, p, t: u,
        running_cost=lambda x, u, p, t: 0.5 * (x[0] ** 2 + u[0] ** 2),
        t0=0.0,
        tf=T,
        x0_lb=[1.0],
        x0_ub=[1.0],
        state_names=["x"],
        control_names=["u"],
    )
    exact = {
        "x": lambda t: np.cosh(T - np.asarray(t)) / np.cosh(T),
        "u": lambda t: -np.sinh(T - np.asarray(t)) / np.cosh(T),
        "costate": lambda t: np.sinh(T - np.asarray(t)) / np.cosh(T),
    }
    return ClassicProblem(
        name="lq",
        title=f"Linear-quadratic (T = {T:g})",
        ocp=ocp,
        mesh=Mesh.uniform(1, 24, "lgr"),
        guess=linear_guess(0.0, T, [1.0], [1.0], [0.0]),
        reference=0.5 * math.tanh(T),
        quantity="J",
        source="analytic: J* = tanh(T)/2, lambda = sinh(T - t)/cosh(T)",
        tolerance=1e-10,
        value=cost,
        notes="entire solution: spectral convergence; costate checked by the covector mapping",
        exact=exact,
    )


# ---------------------------------------------------------------------------------------------
def hypersensitive_limit(x0: float = 1.0, xf: float = 1.5) -> float:
    """Optimal cost of the hypersensitive problem as ``tf -> oo`` (closed form).

    For large ``tf`` the optimum leaves ``x0`` along the stable manifold, rests near 0 and
    reaches ``xf`` along the unstable one. The Hamilton-Jacobi-Bellman equation of the
    infinite-horizon problem gives the cost-to-go ``V'(x) = x (sqrt(x^4 + 1) - x^2)`` and
    cost-to-come ``W'(x) = x (sqrt(x^4 + 1) + x^2)``; with ``z = x^2``,
    ``V(x0) = 1/4 [z sqrt(z^2+1) + asinh z - z^2]`` at ``z = x0^2`` and
    ``W(xf) = 1/4 [z sqrt(z^2+1) + asinh z + z^2]`` at ``z = xf^2``. The finite-horizon optimum
    differs by terms of order ``exp(-tf)``.
    """

    def base(z: float) -> float:
        return z * math.sqrt(z * z + 1.0) + math.asinh(z)

    z0, zf = x0 * x0, xf * xf
    return 0.25 * (base(z0) - z0 * z0) + 0.25 * (base(zf) + zf * zf)


def graded_breaks(layer: float, tf: float, per_side: int = 7, ratio: float = 2.0) -> tuple[float, ...]:
    """Mesh breaks on [0, 1] graded geometrically into both ends, first interval ``layer / tf``."""
    widths = layer * ratio ** np.arange(per_side)
    left = np.cumsum(widths) / tf
    if left[-1] >= 0.5:
        raise ValueError("boundary layers overlap: fewer intervals per side or a longer tf")
    inner = np.concatenate(([0.0], left))
    return tuple(float(b) for b in np.concatenate((inner, 1.0 - inner[::-1])))


def hypersensitive(tf: float = 1000.0) -> ClassicProblem:
    """Hypersensitive problem (Rao & Mease 2000): minimise J = 1/2 int_0^tf (x^2 + u^2) dt,
    x' = -x^3 + u, x(0) = 1, x(tf) = 1.5.

    Source: A. V. Rao and K. D. Mease, "Eigenvector approximate dichotomic basis method for
    solving hyper-sensitive optimal control problems", Optim. Control Appl. Meth. 21 (2000).
    Reference: the ``tf -> oo`` closed form of :func:`hypersensitive_limit` (3.3620...), exact
    up to ``O(exp(-tf))``; for comparison, PROPT's published run at tf = 10 reports
    int (x^2 + u^2) = 6.7239 (J = 3.3620). The solution has boundary layers of width ~1 at
    both ends and is ~0 in between, so a uniform mesh wastes its nodes: the suggested mesh is
    a *fixed* geometric grading into both ends (no automatic refinement here), degree 8 each.
    """
    breaks = graded_breaks(0.25, tf, per_side=8, ratio=1.8)
    mesh = Mesh(breaks, (8,) * (len(breaks) - 1), "lgl")
    ocp = OptimalControlProblem(
        n_x=1,
        n_u=1,
        dynamics=lambda x, u, p, t: -x[0] ** 3 + u[0],
        running_cost=lambda x, u, p, t: 0.5 * (x[0] ** 2 + u[0] ** 2),
        t0=0.0,
        tf=float(tf),
        x0_lb=[1.0],
        x0_ub=[1.0],
        xf_lb=[1.5],
        xf_ub=[1.5],
        state_names=["x"],
        control_names=["u"],
    )
    decay = lambda t: np.exp(-np.asarray(t, float)) + 1.5 * np.exp(np.asarray(t, float) - tf)  # noqa: E731
    guess = Guess(x=lambda t: decay(t)[None, :], u=lambda t: np.zeros((1, np.size(t))))
    return ClassicProblem(
        name="hypersensitive",
        title=f"Hypersensitive (tf = {tf:g})",
        ocp=ocp,
        mesh=mesh,
        guess=guess,
        reference=hypersensitive_limit(),
        quantity="J",
        source="Rao & Mease (2000); reference: tf -> oo closed form (HJB), error O(exp(-tf))",
        tolerance=1e-8,
        value=cost,
        notes="fixed mesh graded into both boundary layers (17 intervals x degree 8)",
    )


# ---------------------------------------------------------------------------------------------
def goddard() -> ClassicProblem:
    """Goddard rocket, Betts' form: maximise the final altitude h(tf) of a vertical ascent.

    h' = v, v' = (T - sigma v^2 exp(-h / h0)) / m - g, m' = -T / c, with g = 32.174 ft/s^2,
    h0 = 23800 ft, and (Bryson's normalisation, which Betts uses) T_max = 2 m(0) g =
    193.044 lbf, c = sqrt(3.264 g h0) = 1580.9425 ft/s, sigma = 0.711 T_max / c^2 =
    5.4915e-5 slug/ft; h(0) = v(0) = 0, m(0) = 3 slug, m(tf) = 1 slug, tf free. (With
    T_max = 200 lbf, as in some re-implementations, the optimum is ~18744 ft instead.) Source: J. T. Betts, *Practical
    Methods for Optimal Control and Estimation Using Nonlinear Programming*, 2nd ed. (SIAM
    2010), Sec. 4.14: h(tf)* = 18550.872 ft, from a three-phase formulation with the singular
    arc imposed. Here it is one phase: the thrust is bang-singular-bang, so a polynomial
    control oscillates around the switches and the altitude converges only algebraically.
    """
    g, h0, m0 = 32.174, 23800.0, 3.0
    tmax = 2.0 * m0 * g
    c = math.sqrt(3.264 * g * h0)
    sigma = 0.711 * tmax / c**2

    def dynamics(x, u, p, t):
        h, v, m = x[0], x[1], x[2]
        drag = sigma * v**2 * ca.exp(-h / h0)
        return ca.vertcat(v, (u[0] - drag) / m - g, -u[0] / c)

    ocp = OptimalControlProblem(
        n_x=3,
        n_u=1,
        dynamics=dynamics,
        endpoint_cost=lambda x0, xf, p, t0, tf: -xf[0],
        t0=0.0,
        tf=None,
        tf_bounds=(10.0, 100.0),
        x_lb=[0.0, 0.0, 1.0],
        x_ub=[1e5, 1e4, 3.0],
        u_lb=[0.0],
        u_ub=[tmax],
        x0_lb=[0.0, 0.0, 3.0],
        x0_ub=[0.0, 0.0, 3.0],
        xf_lb=[0.0, 0.0, 1.0],
        xf_ub=[1e5, 1e4, 1.0],
        x_scale=[1e4, 1e3, 1.0],
        u_scale=[100.0],
        cost_scale=1e-4,
        state_names=["h", "v", "m"],
        control_names=["T"],
    )
    return ClassicProblem(
        name="goddard",
        title="Goddard rocket (Betts), max h(tf)",
        ocp=ocp,
        mesh=Mesh.uniform(10, 6, "lgl"),
        guess=linear_guess(0.0, 40.0, [0.0, 0.0, 3.0], [18000.0, 0.0, 1.0], [100.0]),
        reference=18550.872,
        quantity="h(tf) ft",
        source="Betts (2010) Sec. 4.14: h(tf)* = 18550.872 ft (three-phase, singular arc)",
        tolerance=3e-4,
        value=lambda sol: float(sol.x[0, -1]),
        notes="bang-singular-bang thrust in one phase: algebraic convergence",
    )


# ---------------------------------------------------------------------------------------------
def orbit_raising(radius: float = 1.525) -> ClassicProblem:
    """Minimum-time low-thrust orbit raising (Bryson & Ho 1975, Sec. 2.5, in reverse).

    States r, v_r, v_theta (mu = 1, r(0) = 1, circular start), thrust T = 0.1405 along
    (w1, w2), mass m = 1 - 0.0749 t. The unit direction is relaxed to the path constraint
    w1^2 + w2^2 <= 1 (a throttle): a minimum-time optimum uses full thrust, so the relaxed
    problem has the same solution (the tests check |w| = 1 at the nodes), and IPOPT converges
    in tens of iterations instead of the hundreds the equality w1^2 + w2^2 = 1 takes. Bryson & Ho
    maximise the radius reached in t = 3.32 (193 days) and find r(tf) = 1.525; the dual
    problem solved here is the minimum time to reach the circular orbit of radius 1.525, whose
    optimum is therefore tf* = 3.32. Both published numbers have 3-4 digits, so the test
    asserts 1e-3 (the discretisation itself is converged far below that).
    """
    thrust, mdot = 0.1405, 0.0749

    def dynamics(x, u, p, t):
        r, vr, vt = x[0], x[1], x[2]
        a = thrust / (1.0 - mdot * t)
        return ca.vertcat(vr, vt**2 / r - 1.0 / r**2 + a * u[0], -vr * vt / r + a * u[1])

    ocp = OptimalControlProblem(
        n_x=3,
        n_u=2,
        dynamics=dynamics,
        endpoint_cost=lambda x0, xf, p, t0, tf: tf,
        path=lambda x, u, p, t: u[0] ** 2 + u[1] ** 2,
        path_lb=[0.0],
        path_ub=[1.0],
        boundary=lambda x0, xf, p, t0, tf: xf[2] - 1.0 / ca.sqrt(xf[0]),
        t0=0.0,
        tf=None,
        tf_bounds=(1.0, 10.0),
        x_lb=[0.5, -5.0, 0.0],
        x_ub=[5.0, 5.0, 5.0],
        u_lb=[-1.0, -1.0],
        u_ub=[1.0, 1.0],
        x0_lb=[1.0, 0.0, 1.0],
        x0_ub=[1.0, 0.0, 1.0],
        xf_lb=[radius, 0.0, 0.0],
        xf_ub=[radius, 0.0, 5.0],
        state_names=["r", "v_r", "v_theta"],
        control_names=["w1", "w2"],
    )
    return ClassicProblem(
        name="orbit_raising",
        title=f"Orbit raising, min time to r = {radius:g}",
        ocp=ocp,
        mesh=Mesh.uniform(4, 10, "lgl"),
        guess=linear_guess(0.0, 3.0, [1.0, 0.0, 1.0], [radius, 0.0, 1.0 / math.sqrt(radius)], [0.0, 1.0]),
        reference=3.32,
        quantity="tf",
        source="Bryson & Ho (1975) Sec. 2.5: r = 1.525 reached at tf = 3.32 (193 days)",
        tolerance=1e-3,
        value=final_time,
        notes="reference known to 3-4 digits only",
    )


PROBLEMS: dict[str, Callable[[], ClassicProblem]] = {
    "bryson_denham": bryson_denham,
    "brachistochrone": brachistochrone,
    "lq": lq,
    "hypersensitive": hypersensitive,
    "goddard": goddard,
    "orbit_raising": orbit_raising,
}


def get_problem(name: str) -> ClassicProblem:
    try:
        return PROBLEMS[name]()
    except KeyError:
        raise ValueError(f"unknown problem {name!r}; expected one of {sorted(PROBLEMS)}") from None


def run_problem(
    name: str | ClassicProblem, mesh: Optional[Mesh] = None, ipopt: Optional[dict] = None
) -> dict:
    """Solve one classic problem and compare it with its reference.

    Returns ``name, title, quantity, value, reference, rel_error, tolerance, passed, success,
    status, nodes`` (state points), ``intervals, iterations, setup_s, solve_s, time_s`` and
    ``source``.
    """
    prob = get_problem(name) if isinstance(name, str) else name
    start = time.perf_counter()
    tr = prob.transcription(mesh, ipopt)
    sol = tr.solve(prob.guess)
    total = time.perf_counter() - start
    value = prob.value(sol)
    rel = abs(value - prob.reference) / abs(prob.reference)
    return {
        "name": prob.name,
        "title": prob.title,
        "quantity": prob.quantity,
        "value": value,
        "reference": prob.reference,
        "rel_error": rel,
        "tolerance": prob.tolerance,
        "passed": bool(sol.success and rel <= prob.tolerance),
        "success": sol.success,
        "status": sol.return_status,
        "nodes": tr.mesh.n_state_points,
        "intervals": tr.mesh.intervals,
        "iterations": sol.iterations,
        "setup_s": sol.setup_time,
        "solve_s": sol.solve_time,
        "time_s": total,
        "source": prob.source,
        "solution": sol,
    }
