"""Fast independent propagation of the chain model under piecewise-polynomial controls (CVODES).

The same check as :mod:`tetheropt.workflows.verify` (the controls exactly as represented,
integrated from the initial state with tight tolerances, interval by interval, since controls
may jump at interval breaks), with the integration done in compiled code: SUNDIALS' CVODES
through CasADi, on the CasADi right-hand side :attr:`ChainModel.rhs` (the one source of the
dynamics), instead of SciPy's DOP853 calling that function from Python at every stage.

Controls are a :class:`PiecewisePolynomial`: on interval ``k`` (times ``[t_k, t_{k+1}]``) each
control is a Chebyshev series in ``s = 2 (t - t_k) / (t_{k+1} - t_k) - 1``. A zero-order hold
(piecewise-constant tensions, :class:`~tetheropt.ocp.shooting.ShootingSolution`) is the degree-0
case; a pseudospectral solution's interval polynomials (:class:`~tetheropt.ocp.transcription.
OCPSolution`) are converted exactly (interpolation through the same control nodes, in a
well-conditioned basis). Inside an interval the control is a smooth function of time in the
integrator's right-hand side, so the multistep method never steps across a jump.

Method: CVODES' Adams-Moulton formulas with functional (fixed-point) iteration: the chain is
not stiff on these time scales, and no Jacobian is formed. Each interval is one integrator
call on normalised time ``tau in [0, 1]`` (``dx/dtau = h f``), outputs at the requested times
inside it (CVODES' own interpolation, error-controlled like its steps); consecutive intervals
that share the normalised output grid and degree run in one :meth:`casadi.Function.mapaccum`
call. Tolerances are CVODES' ``reltol`` / ``abstol`` (same numbers as DOP853's ``rtol`` /
``atol``; both control a local error estimate per step, so the two answers differ by a few
times the tolerance, as the benchmark ``benchmarks/bench_propagation.py`` prints).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from typing import Optional, Sequence, Union

import casadi as ca
import numpy as np
from numpy.polynomial import chebyshev

from ..ocp.integrate import DEFAULT_BUDGET, Budget, IntegrationError, integrate
from ..ocp.mesh import control_support
from ..ocp.shooting import ShootingSolution
from ..ocp.transcription import OCPSolution
from ..tether.model import ChainModel
from .verify import Propagation

#: integration methods of :func:`propagate`
METHODS = ("cvodes", "dop853")

#: normalised output positions closer than this to an interval's end are taken as the end
TAU_ROUND = 1e-13

#: normalised output positions are rounded to this many digits (a time error of at most
#: 1e-12 of an interval), so that intervals with the same output pattern share one integrator
TAU_DIGITS = 12


@dataclass(frozen=True)
class PiecewisePolynomial:
    """Controls on consecutive time intervals, each a Chebyshev series (see the module docstring).

    ``breaks`` (K + 1,) increasing times; ``coefficients[k]`` of shape ``(n_u, degree_k + 1)``.
    """

    breaks: np.ndarray
    coefficients: tuple[np.ndarray, ...]

    def __post_init__(self) -> None:
        b = np.asarray(self.breaks, dtype=float)
        if b.ndim != 1 or b.size < 2 or np.any(np.diff(b) <= 0):
            raise ValueError("breaks must be at least two strictly increasing times")
        if len(self.coefficients) != b.size - 1:
            raise ValueError(f"need one coefficient array per interval ({b.size - 1}), got {len(self.coefficients)}")
        if len({np.shape(c)[0] for c in self.coefficients}) != 1:
            raise ValueError("every interval needs the same number of controls")
        object.__setattr__(self, "breaks", b)

    @property
    def intervals(self) -> int:
        return len(self.coefficients)

    @property
    def n_u(self) -> int:
        return int(np.shape(self.coefficients[0])[0])

    def degree(self, k: int) -> int:
        return int(np.shape(self.coefficients[k])[1]) - 1

    @classmethod
    def zero_order_hold(cls, breaks: Sequence[float], values: np.ndarray) -> "PiecewisePolynomial":
        """Piecewise-constant controls: ``values[:, k]`` held on interval ``k``."""
        v = np.atleast_2d(np.asarray(values, dtype=float))
        return cls(np.asarray(breaks, dtype=float), tuple(v[:, k : k + 1].copy() for k in range(v.shape[1])))

    @classmethod
    def interpolating(
        cls, breaks: Sequence[float], points: Sequence[np.ndarray], values: Sequence[np.ndarray]
    ) -> "PiecewisePolynomial":
        """On each interval the polynomial of degree ``len(points[k]) - 1`` through ``values[k]``
        (shape ``(n_u, len(points[k]))``) at normalised ``points[k]`` in ``[-1, 1]``."""
        coeffs = []
        for pts, val in zip(points, values):
            vander = chebyshev.chebvander(np.asarray(pts, dtype=float), len(pts) - 1)
            coeffs.append(np.linalg.solve(vander, np.atleast_2d(val).T).T)
        return cls(np.asarray(breaks, dtype=float), tuple(coeffs))

    def locate(self, t: np.ndarray) -> np.ndarray:
        idx = np.searchsorted(self.breaks, np.atleast_1d(np.asarray(t, dtype=float)), side="right") - 1
        return np.clip(idx, 0, self.intervals - 1)

    def __call__(self, t: np.ndarray, interval: Optional[int] = None) -> np.ndarray:
        """Controls at times ``t`` (shape ``(n_u, len(t))``; at a break, the right interval's)."""
        t = np.atleast_1d(np.asarray(t, dtype=float))
        which = self.locate(t) if interval is None else np.full(t.size, interval)
        out = np.empty((self.n_u, t.size))
        for k in np.unique(which):
            sel = which == k
            a, b = self.breaks[k], self.breaks[k + 1]
            s = 2.0 * (t[sel] - a) / (b - a) - 1.0
            out[:, sel] = chebyshev.chebval(s, self.coefficients[k].T)
        return out


Controlled = Union[ShootingSolution, OCPSolution]


def control_schedule(sol: Controlled) -> PiecewisePolynomial:
    """The controls of a solution exactly as its transcription represents them."""
    if isinstance(sol, ShootingSolution):
        return PiecewisePolynomial.zero_order_hold(sol.t_state, sol.u)
    mesh = sol.mesh
    breaks = sol.times(np.asarray(mesh.breaks))
    points, values = [], []
    for k in range(mesh.intervals):
        pts, _ = control_support(mesh, k)
        points.append(pts)
        values.append(sol.u[:, mesh.control_slice(k)])
    return PiecewisePolynomial.interpolating(breaks, points, values)


def _clenshaw(coeffs: ca.SX, s: ca.SX) -> ca.SX:
    """Chebyshev series ``sum_j coeffs[:, j] T_j(s)`` (columns), by Clenshaw's recurrence."""
    n = coeffs.shape[1]
    b1 = ca.SX.zeros(coeffs.shape[0])
    b2 = ca.SX.zeros(coeffs.shape[0])
    for j in range(n - 1, 0, -1):
        b1, b2 = coeffs[:, j] + 2.0 * s * b1 - b2, b1
    return coeffs[:, 0] + s * b1 - b2


@lru_cache(maxsize=256)
def _interval_integrator(
    n: int, degree: int, tau: tuple[float, ...], rtol: float, atol: float, clip: bool, max_steps: int
) -> ca.Function:
    """``(x0, p) -> (x_end, vec(x at tau))`` for one interval of normalised time ``tau in [0, 1]``;
    ``p = [h, q (n - 1), vec(coefficients) (n (degree + 1)), lo (n), hi (n)]``."""
    model = ChainModel(n)
    x = ca.SX.sym("x", 4 * n)
    h, q = ca.SX.sym("h"), ca.SX.sym("q", n - 1)
    c = ca.SX.sym("c", n, degree + 1)
    lo, hi = ca.SX.sym("lo", n), ca.SX.sym("hi", n)
    tau_s = ca.SX.sym("tau")
    u = _clenshaw(c, 2.0 * tau_s - 1.0)
    if clip:
        u = ca.fmin(ca.fmax(u, lo), hi)
    p = ca.vertcat(h, q, ca.vec(c), lo, hi)
    dae = {"x": x, "p": p, "t": tau_s, "ode": h * model.rhs(x, u, q)}
    opts = {
        "abstol": atol,
        "reltol": rtol,
        "max_num_steps": max_steps,
        "linear_multistep_method": "adams",
        "nonlinear_solver_iteration": "functional",
    }
    integ = ca.integrator("chain_interval", "cvodes", dae, 0.0, list(tau), opts)
    x0, pm = ca.MX.sym("x0", 4 * n), ca.MX.sym("p", p.numel())
    xs = integ(x0=x0, p=pm)["xf"]
    return ca.Function("chain_interval_out", [x0, pm], [xs[:, -1], ca.vec(xs)], ["x0", "p"], ["xf", "xs"])


@lru_cache(maxsize=256)
def _run(
    n: int, degree: int, tau: tuple[float, ...], rtol: float, atol: float, clip: bool, max_steps: int, length: int
) -> ca.Function:
    """``length`` consecutive intervals of :func:`_interval_integrator` in one call."""
    one = _interval_integrator(n, degree, tau, rtol, atol, clip, max_steps)
    return one if length == 1 else one.mapaccum("chain_intervals", length)


def clear_integrator_cache() -> None:
    """Forget the integrators built so far (they are built once per output pattern and degree;
    the benchmark clears them to time a first call)."""
    _run.cache_clear()
    _interval_integrator.cache_clear()


def propagate(
    model: ChainModel,
    q: np.ndarray,
    x0: np.ndarray,
    controls: PiecewisePolynomial,
    t_eval: np.ndarray,
    rtol: float = 1e-11,
    atol: float = 1e-12,
    clip: Optional[tuple[np.ndarray, np.ndarray]] = None,
    method: str = "cvodes",
    budget: Budget = DEFAULT_BUDGET,
) -> Propagation:
    """Propagate ``x0`` from ``controls.breaks[0]`` under ``controls``, output at ``t_eval``.

    ``t_eval`` must be sorted and within the breaks; ``q`` are the mass ratios; ``clip =
    (lower, upper)`` applies the controls clipped to these bounds. ``method``: ``"cvodes"``
    (this module's method) or ``"dop853"``, the reference: SciPy's DOP853 on the NumPy
    right-hand side of the model, interval by interval with dense output (the method of
    :func:`tetheropt.workflows.verify.propagate_solution`, for any schedule). ``budget``: DOP853
    runs within it (:func:`tetheropt.ocp.integrate.integrate`); CVODES may take at most
    ``budget.max_steps`` steps between two output times. Never raises on an integration failure
    or a spent budget (``success = False`` with the message)."""
    if method not in METHODS:
        raise ValueError(f"method must be one of {METHODS}, got {method!r}")
    t_eval = np.asarray(t_eval, dtype=float)
    b = controls.breaks
    n = model.n
    if controls.n_u != n:
        raise ValueError(f"controls have {controls.n_u} rows, the chain has {n} segments")
    if t_eval.size and (np.any(np.diff(t_eval) < 0) or t_eval[0] < b[0] or t_eval[-1] > b[-1]):
        raise ValueError("t_eval must be sorted and inside the control breaks")
    if method == "dop853":
        return _dop853(model, q, x0, controls, t_eval, rtol, atol, clip, budget)
    xs = np.full((model.n_x, t_eval.size), np.nan)
    us = controls(t_eval)
    if clip is not None:
        us = np.clip(us, clip[0][:, None], clip[1][:, None])
    lo = np.full(n, -np.inf) if clip is None else np.asarray(clip[0], dtype=float)
    hi = np.full(n, np.inf) if clip is None else np.asarray(clip[1], dtype=float)
    qv = np.asarray(q, dtype=float).ravel()
    # per interval: its output points (normalised) and the key of the integrator it needs
    which = controls.locate(t_eval)
    plans = []
    for k in range(controls.intervals):
        sel = np.flatnonzero(which == k)
        h = b[k + 1] - b[k]
        tau = (t_eval[sel] - b[k]) / h
        at_end = tau >= 1.0 - TAU_ROUND
        grid = tuple(np.round(np.append(tau[~at_end], 1.0), TAU_DIGITS))
        plans.append((sel, at_end, grid, controls.degree(k)))
    x = np.asarray(x0, dtype=float).ravel().copy()
    k = 0
    try:
        while k < controls.intervals:
            sel, at_end, grid, deg = plans[k]
            run = k + 1
            while run < controls.intervals and plans[run][2] == grid and plans[run][3] == deg:
                run += 1
            length = run - k
            fn = _run(n, deg, grid, float(rtol), float(atol), clip is not None, int(budget.max_steps), length)
            pars = np.column_stack(
                [np.concatenate(([b[j + 1] - b[j]], qv, controls.coefficients[j].ravel(order="F"), lo, hi))
                 for j in range(k, run)]
            )
            xe, xall = fn(x, pars)
            xe = np.asarray(xe).reshape(model.n_x, length)
            xall = np.asarray(xall).reshape(model.n_x, -1, order="F")
            m = len(grid)
            for i, j in enumerate(range(k, run)):
                sel_j, end_j, _, _ = plans[j]
                block = xall[:, i * m : (i + 1) * m]
                xs[:, sel_j[~end_j]] = block[:, : m - 1]
                xs[:, sel_j[end_j]] = block[:, -1:]
            x = xe[:, -1].copy()
            k = run
    except RuntimeError as err:
        return Propagation(t_eval, xs, us, False, f"interval {k}: {str(err).splitlines()[-1]}")
    if not np.all(np.isfinite(xs)):
        return Propagation(t_eval, xs, us, False, "non-finite state")
    return Propagation(t_eval, xs, us, True, "ok")


def propagate_solution(
    model: ChainModel,
    q: np.ndarray,
    sol: Controlled,
    t_eval: np.ndarray,
    rtol: float = 1e-11,
    atol: float = 1e-12,
    clip: Optional[tuple[np.ndarray, np.ndarray]] = None,
    method: str = "cvodes",
    budget: Budget = DEFAULT_BUDGET,
) -> Propagation:
    """:func:`tetheropt.workflows.verify.propagate_solution` for any solution: ``sol``'s
    controls as represented (ZOH for a shooting solution, interval polynomials for a
    pseudospectral one), from ``sol``'s initial state, by ``method`` (see :func:`propagate`)."""
    return propagate(model, q, sol.x[:, 0], control_schedule(sol), t_eval, rtol, atol, clip, method, budget)



def _dop853(
    model: ChainModel,
    q: np.ndarray,
    x0: np.ndarray,
    controls: PiecewisePolynomial,
    t_eval: np.ndarray,
    rtol: float,
    atol: float,
    clip: Optional[tuple[np.ndarray, np.ndarray]],
    budget: Budget,
) -> Propagation:
    """The reference method of :func:`propagate` (SciPy, a Python call of the model per stage)."""

    def control(t: np.ndarray, interval: Optional[int] = None) -> np.ndarray:
        u = controls(t, interval=interval)
        return u if clip is None else np.clip(u, clip[0][:, None], clip[1][:, None])

    xs = np.full((model.n_x, t_eval.size), np.nan)
    which = controls.locate(t_eval)
    x = np.asarray(x0, dtype=float).ravel().copy()
    b = controls.breaks
    for k in range(controls.intervals):
        fun = model.numpy_rhs(lambda t, _x, k=k: control(np.array([t]), interval=k)[:, 0], q)
        try:
            res = integrate(fun, (b[k], b[k + 1]), x, rtol=rtol, atol=atol, dense_output=True, budget=budget,
                            what=f"interval {k}")
        except IntegrationError as exc:  # a failed propagation, not an exception
            return Propagation(t_eval, xs, control(t_eval), False, str(exc))
        if not res.success or not np.all(np.isfinite(res.y)):
            return Propagation(t_eval, xs, control(t_eval), False, f"interval {k}: {res.message}")
        sel = which == k
        xs[:, sel] = res.sol(t_eval[sel])
        x = res.y[:, -1]
    return Propagation(t_eval, xs, control(t_eval), True, "ok")
