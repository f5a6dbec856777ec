"""Independent check of an optimum: propagate its controls with SciPy and compare.

The controls are evaluated exactly as the transcription represents them (each interval's
Lagrange polynomial through its control nodes, :meth:`OCPSolution.control_at`), and the
dynamics come from the CasADi model as a NumPy right-hand side. Integration is DOP853 with
tight tolerances, interval by interval (controls may jump at breaks), from the optimal initial
state. Nothing of the NLP's collocation enters the propagated trajectory.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Optional

import numpy as np
from scipy.integrate import solve_ivp

from ..ocp.transcription import OCPSolution
from ..tether.model import ChainModel


@dataclass
class Propagation:
    """A propagated trajectory on the requested time grid."""

    t: np.ndarray  # (m,)
    x: np.ndarray  # (n_x, m)
    u: np.ndarray  # (n_u, m) controls applied
    success: bool
    message: str


def propagate_solution(
    model: ChainModel,
    q: np.ndarray,
    sol: OCPSolution,
    t_eval: np.ndarray,
    rtol: float = 1e-11,
    atol: float = 1e-12,
    clip: Optional[tuple[np.ndarray, np.ndarray]] = None,
) -> Propagation:
    """Propagate ``sol``'s controls from ``sol``'s initial state, output at ``t_eval`` (sorted).

    ``clip = (lower, upper)`` applies the control polynomials clipped to these bounds: what a
    tether can actually apply where the polynomial leaves the bounds between nodes.
    """
    t_eval = np.asarray(t_eval, dtype=float)
    xs = np.empty((model.n_x, t_eval.size))

    def control(t: np.ndarray, interval: Optional[int] = None) -> np.ndarray:
        u = sol.control_at(t, interval=interval)
        return u if clip is None else np.clip(u, clip[0][:, None], clip[1][:, None])

    us = control(t_eval)
    x0 = sol.x[:, 0].copy()
    for k in range(sol.mesh.intervals):
        ta, tb = sol.interval_times(k)
        last = k == sol.mesh.intervals - 1
        sel = (t_eval >= ta) & ((t_eval <= tb) if last else (t_eval < tb))
        fun = model.numpy_rhs(lambda t, x, k=k: control(np.array([t]), interval=k)[:, 0], q)
        res = solve_ivp(fun, (ta, tb), x0, method="DOP853", rtol=rtol, atol=atol, dense_output=True)
        if not res.success or not np.all(np.isfinite(res.y)):
            return Propagation(t_eval, xs, us, False, f"interval {k}: {res.message}")
        xs[:, sel] = res.sol(t_eval[sel])
        x0 = res.y[:, -1]
    return Propagation(t_eval, xs, us, True, "ok")
