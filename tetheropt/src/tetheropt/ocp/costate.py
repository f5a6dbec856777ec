"""Checks of the costate estimates of a solution (covector mapping, :mod:`tetheropt.ocp.transcription`).

Along an optimal trajectory the Hamiltonian ``H = L + lambda^T f`` satisfies
``dH/dt = dH/dt|_explicit`` (partial derivative at fixed ``x, u, lambda``), whatever the
control structure. For the rendezvous problem the only explicit time dependence is the
payload position in the running cost, so this compares the total derivative of ``H`` along
the collocated solution (spectral differentiation of the nodal values on each interval) with
the explicit partial evaluated at the nodes. Without a running cost ``L = 0``.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from .collocation import differentiation_matrix
from .mesh import control_support
from .problem import OptimalControlProblem
from .transcription import OCPSolution


def hamiltonian_functions(ocp: OptimalControlProblem) -> ca.Function:
    """``(x, u, p, t, lambda) -> (H, dH/dt explicit)``."""
    x, u, p, t = ca.SX.sym("x", ocp.n_x), ca.SX.sym("u", ocp.n_u), ca.SX.sym("p", ocp.n_p), ca.SX.sym("t")
    lam = ca.SX.sym("lam", ocp.n_x)
    fns = ocp.functions
    running = fns["L"](x, u, p, t) if "L" in fns else ca.SX(0)
    h = running + ca.dot(lam, fns["f"](x, u, p, t))
    return ca.Function("hamiltonian", [x, u, p, t, lam], [h, ca.jacobian(h, t)])


def hamiltonian_check(ocp: OptimalControlProblem, sol: OCPSolution) -> dict:
    """Largest mismatch between ``dH/dt`` along the solution and its explicit partial.

    Returns the mismatch over all collocation points and over interior points (interval end
    points excluded, where the LGL costate estimate is known to be least accurate), both
    absolute and relative to ``max |dH/dt explicit|`` (or ``max |H|`` when that vanishes).
    """
    fn = hamiltonian_functions(ocp)
    mesh = sol.mesh
    t_c = sol.t_control
    x_c = sol.state_at(t_c)
    # at a shared LGL break the left interval's node carries the left state; the state is
    # continuous, so one evaluation of the state polynomial serves both sides
    m = t_c.size
    h, h_t = fn.map(m)(x_c, sol.u, np.tile(sol.p[:, None], (1, m)), t_c[None, :], sol.costate)
    h, h_t = np.asarray(h).ravel(), np.asarray(h_t).ravel()
    mism_all, mism_inner = [], []
    for k in range(mesh.intervals):
        sl = mesh.control_slice(k)
        pts, bary = control_support(mesh, k)
        ta, tb = sol.interval_times(k)
        d = differentiation_matrix(pts, bary) * (2.0 / (tb - ta))
        diff = np.abs(d @ h[sl] - h_t[sl])
        mism_all.append(diff)
        mism_inner.append(diff[1:-1] if diff.size > 2 else diff[:0])
    scale = float(np.max(np.abs(h_t)))
    if scale == 0.0:
        scale = max(float(np.max(np.abs(h))), 1e-300)
    all_max = float(np.max(np.concatenate(mism_all)))
    inner = np.concatenate(mism_inner)
    inner_max = float(np.max(inner)) if inner.size else float("nan")
    return {
        "max_abs": all_max,
        "max_rel": all_max / scale,
        "interior_max_abs": inner_max,
        "interior_max_rel": inner_max / scale,
        "scale": scale,
        "hamiltonian_range": [float(h.min()), float(h.max())],
    }
