"""Open-loop simulation: propagate a given control history and measure the rendezvous.

Three sources of controls: a saved result (its transcription polynomials, i.e. a re-run of the
verification from the saved data), a CSV table ``nu, u1..un`` (piecewise linear in ``nu``,
started from the scenario's guess state), or the fixed-length guess of :mod:`tetheropt.tether.guess`.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from scipy.integrate import solve_ivp

from ..io.results import RendezvousResult, named_columns, read_table
from ..tether.guess import fixed_length_guess, initial_state
from ..tether.metrics import history_metrics
from ..tether.rendezvous import RendezvousProblem, build_problem, state_names
from ..tether.scenario import Scenario
from .solve import dense_grid, distance_m, result_solution
from .verify import propagate_solution


def _result_from_history(
    problem: RendezvousProblem, nu: np.ndarray, x: np.ndarray, u: np.ndarray, source: str, q: np.ndarray | None = None
) -> RendezvousResult:
    sc = problem.scenario
    n = sc.n
    t_min = sc.minutes(nu)
    d = distance_m(problem, nu, x)
    dense = {"nu": nu, "time_min": t_min, "distance_prop_m": d}
    dense.update(named_columns([f"u{j}" for j in range(1, n + 1)], u))
    dense.update(named_columns([f"{s}_prop" for s in state_names(n)], x))
    metrics = history_metrics(sc, t_min, x, u, d)
    summary = {
        "source": source,
        "capture_node": sc.capture_node,
        "n_segments": n,
        "mass_ratios": (problem.q if q is None else np.asarray(q, dtype=float)).tolist(),
        "metrics": {"propagated": metrics},
    }
    return RendezvousResult(sc.to_dict(), {"success": True, "status": "simulation"}, {}, summary, {}, {}, dense)


def simulate_guess(sc: Scenario) -> RendezvousResult:
    """The fixed-length guess (length-holding tensions) as a simulation result."""
    problem = build_problem(sc)
    g = fixed_length_guess(problem)
    nu = dense_grid(sc)
    return _result_from_history(problem, nu, g.x(nu), g.u(nu), "fixed-length guess")


def simulate_controls_csv(sc: Scenario, path: str | Path) -> RendezvousResult:
    """Propagate tensions from a CSV (columns ``nu`` and ``u1..un``) from the guess state."""
    table = read_table(Path(path))
    names = ["nu"] + [f"u{j}" for j in range(1, sc.n + 1)]
    missing = [k for k in names if k not in table]
    if missing:
        raise ValueError(f"{path}: missing column(s) {missing}; expected {names}")
    knots = table["nu"]
    if np.any(np.diff(knots) < 0):
        raise ValueError(f"{path}: column nu must be non-decreasing")
    problem = build_problem(sc)
    uk = np.vstack([table[f"u{j}"] for j in range(1, sc.n + 1)])

    def control(t: float, x: np.ndarray) -> np.ndarray:
        return np.array([np.interp(t, knots, row) for row in uk])

    nu = dense_grid(sc)
    res = solve_ivp(
        problem.model.numpy_rhs(control, problem.q),
        (nu[0], nu[-1]),
        initial_state(problem),
        method="DOP853",
        rtol=sc.rtol,
        atol=sc.atol,
        t_eval=nu,
    )
    if not res.success:
        raise RuntimeError(f"propagation failed: {res.message}")
    u = np.column_stack([control(t, None) for t in nu])
    return _result_from_history(problem, nu, res.y, u, f"controls from {path}")


def simulate_result(result: RendezvousResult) -> RendezvousResult:
    """Re-propagate a saved result's controls (transcription polynomials) from its initial state."""
    sc = Scenario.from_dict(result.scenario)
    problem = build_problem(sc)
    sol = result_solution(result)
    nu = dense_grid(sc)
    prop = propagate_solution(problem.model, sol.p, sol, nu, sc.rtol, sc.atol)  # the result's (optimal) ratios
    if not prop.success:
        raise RuntimeError(f"propagation failed: {prop.message}")
    return _result_from_history(problem, nu, prop.x, prop.u, "saved result", sol.p)


__all__ = ["simulate_guess", "simulate_controls_csv", "simulate_result"]
