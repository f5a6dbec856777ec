"""Independent check of an optimum: fly its tensions in a SciPy propagation and compare.

"Flown" means the tensions as they would be commanded: the transcription's control function
(:meth:`OCPSolution.control_at`: piecewise constant, piecewise linear, or each interval's
Lagrange polynomial) clipped to the tension bounds, because a tether can neither push nor
exceed its rated tension. For piecewise-constant and -linear tensions the clipping changes
nothing (they are bounded by construction); for polynomial tensions it is what separates the
note's collocated solution from one that can be flown. The dynamics come from the CasADi model
as a NumPy right-hand side; integration is DOP853 with tight tolerances, mesh interval by
mesh interval (controls may jump at breaks), from the optimal initial state. Nothing of the
NLP's collocation enters the propagated trajectory.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable, Optional

import numpy as np

from ..ocp.integrate import DEFAULT_BUDGET, Budget, IntegrationError, integrate
from ..ocp.transcription import OCPSolution
from ..tether.model import ChainModel


@dataclass
class Propagation:
    """A propagated trajectory on the requested time grid.

    ``segments[k]`` (DOP853 with ``dense=True``): the dense output of mesh interval ``k``, a
    callable ``x(t)``; ``control(t, k)``: the applied control in mesh interval ``k``. ``knots``,
    ``x_knots`` (CVODES, :func:`tetheropt.workflows.propagate.propagate`): the state at every
    output time and control break (what the CVODES adjoint restarts from)."""

    t: np.ndarray  # (m,)
    x: np.ndarray  # (n_x, m)
    u: np.ndarray  # (n_u, m) controls applied
    success: bool
    message: str
    segments: list = field(default_factory=list, repr=False)
    control: Optional[Callable[[float, int], np.ndarray]] = field(default=None, repr=False)
    knots: Optional[np.ndarray] = field(default=None, repr=False)  # CVODES: every output and break time
    x_knots: Optional[np.ndarray] = field(default=None, repr=False)  # CVODES: the state there


def applied_control(
    sol: OCPSolution, clip: Optional[tuple[np.ndarray, np.ndarray]] = None
) -> Callable[[float, int], np.ndarray]:
    """``u(t, k)``: the control of ``sol`` in mesh interval ``k`` at time ``t``, clipped to
    ``clip = (lower, upper)`` if given. Piecewise-constant and -linear controls are evaluated from
    each interval's end values (exact: they are constant or linear on a mesh interval)."""
    lo, hi = (None, None) if clip is None else (np.asarray(clip[0], float), np.asarray(clip[1], float))

    def bound(u: np.ndarray) -> np.ndarray:
        return u if lo is None else np.minimum(np.maximum(u, lo), hi)

    if sol.controls.kind == "polynomial":
        return lambda t, k: bound(sol.control_at(np.array([t]), interval=k)[:, 0])
    ends = []
    for k in range(sol.mesh.intervals):
        ta, tb = sol.interval_times(k)
        u = sol.control_at(np.array([ta, tb]), interval=k)
        ends.append((ta, tb, u[:, 0].copy(), (u[:, 1] - u[:, 0]) / (tb - ta)))

    def control(t: float, k: int) -> np.ndarray:
        ta, _, u0, slope = ends[k]
        return bound(u0 + slope * (t - ta))

    return control


def propagate_solution(
    model: ChainModel,
    q: np.ndarray,
    sol: OCPSolution,
    t_eval: np.ndarray,
    rtol: float = 1e-11,
    atol: float = 1e-12,
    clip: Optional[tuple[np.ndarray, np.ndarray]] = None,
    dense: bool = False,
    budget: Budget = DEFAULT_BUDGET,
) -> Propagation:
    """Propagate ``sol``'s controls from ``sol``'s initial state, output at ``t_eval`` (sorted).

    ``clip = (lower, upper)``: apply the controls clipped to these bounds (the commanded
    tensions, see the module docstring). ``dense``: keep each interval's dense output. Each
    interval is integrated within ``budget``; a spent budget is a failed propagation
    (``success = False``, the reason in ``message``), never an exception or a hang.
    """
    t_eval = np.asarray(t_eval, dtype=float)
    xs = np.empty((model.n_x, t_eval.size))
    control = applied_control(sol, clip)
    us = sol.control_at(t_eval)
    if clip is not None:
        us = np.clip(us, clip[0][:, None], clip[1][:, None])
    x0 = sol.x[:, 0].copy()
    segments = []
    for k in range(sol.mesh.intervals):
        ta, tb = sol.interval_times(k)
        last = k == sol.mesh.intervals - 1
        sel = (t_eval >= ta) & ((t_eval <= tb) if last else (t_eval < tb))
        fun = model.numpy_rhs(lambda t, x, k=k: control(t, k), q)
        try:
            res = integrate(
                fun, (ta, tb), x0, rtol=rtol, atol=atol, dense_output=True, budget=budget, what=f"interval {k}"
            )
        except IntegrationError as exc:  # reported as a failed propagation (not verified), not raised
            return Propagation(t_eval, xs, us, False, str(exc))
        if not res.success or not np.all(np.isfinite(res.y)):
            return Propagation(t_eval, xs, us, False, f"interval {k}: {res.message}")
        xs[:, sel] = res.sol(t_eval[sel])
        if dense:
            segments.append(res.sol)
        x0 = res.y[:, -1]
    return Propagation(t_eval, xs, us, True, "ok", segments, control)
