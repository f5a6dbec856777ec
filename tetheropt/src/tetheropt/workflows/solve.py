"""The end-to-end pipeline: scenario -> NLP -> IPOPT -> independent propagation -> result.

:func:`solve_scenario` never hides a failure: a result whose NLP did not converge keeps
``solver.success = False`` with IPOPT's status, and one whose propagation disagrees with the
collocated path beyond ``verify.tolerance_m`` keeps ``verification.verified = False``.
"""

from __future__ import annotations

from typing import Optional

import numpy as np

from ..io.results import RendezvousResult, named_columns
from ..ocp.costate import hamiltonian_check
from ..ocp.mesh import Mesh
from ..ocp.refine import refine_mesh
from ..ocp.transcription import Guess, OCPSolution, Transcription
from ..tether import geometry
from ..tether.guess import fixed_length_guess
from ..tether.metrics import history_metrics, proximity_metrics
from ..tether.rendezvous import RendezvousProblem, build_problem, state_names
from ..tether.scenario import Scenario
from .verify import Propagation, propagate_solution

#: samples of the uniform grid on which histories are compared and metrics are computed
DENSE_SAMPLES = 3001


def ipopt_options(sc: Scenario) -> dict:
    return {"tol": sc.tol, "max_iter": sc.max_iter}


def solve_scenario(
    sc: Scenario,
    mesh: Optional[Mesh] = None,
    guess: Optional[Guess] = None,
    ipopt: Optional[dict] = None,
) -> RendezvousResult:
    """Solve ``sc`` (on ``mesh``, from ``guess``; defaults from the scenario) and verify it."""
    problem = build_problem(sc, mesh)
    opts = {**ipopt_options(sc), **(ipopt or {})}
    guess = guess or fixed_length_guess(problem)
    if not sc.refine:
        tr = Transcription(problem.ocp, problem.mesh, opts)
        return assemble_result(problem, tr.solve(guess), tr)
    nu = dense_grid(sc)
    checked: dict[int, tuple[OCPSolution, tuple]] = {}  # the refinement's propagations, reused below

    def check(s: OCPSolution) -> float:
        checked[id(s)] = (s, propagated_mismatch_m(problem, s, nu))
        return checked[id(s)][1][-1]

    ref = refine_mesh(problem.ocp, problem.mesh, guess, sc.refine_settings(), opts, check=check)
    done = checked.get(id(ref.solution))
    propagation = done[1] if done is not None and done[0] is ref.solution else None
    result = assemble_result(problem, ref.solution, ref.transcription, propagation)
    result.history = ref.history
    result.summary["refinement"] = {"converged": ref.converged, "reason": ref.reason, "iterations": len(ref.history)}
    return result


def dense_grid(sc: Scenario) -> np.ndarray:
    """The uniform grid (nu) on which histories are compared and metrics computed."""
    return np.linspace(sc.nu_start_rad, sc.nu_end_rad, DENSE_SAMPLES)


def propagated_mismatch_m(
    problem: RendezvousProblem, sol: OCPSolution, nu: np.ndarray, clip: bool = False
) -> tuple[Propagation, np.ndarray, np.ndarray, float]:
    """Independent propagation of ``sol`` on ``nu``: the propagation, collocated and propagated
    distances (m), and their largest difference (m; inf if the propagation failed).

    ``clip``: apply the control polynomials clipped to the tension bounds."""
    sc = problem.scenario
    bounds = problem.ocp.bounds["u"] if clip else None
    prop = propagate_solution(problem.model, sol.p, sol, nu, sc.rtol, sc.atol, bounds)  # p: optimal mass ratios
    d_coll = distance_m(problem, nu, sol.state_at(nu))
    if not prop.success:
        return prop, d_coll, np.full(nu.size, np.nan), float("inf")
    d_prop = distance_m(problem, nu, prop.x)
    diff = float(np.max(np.abs(d_prop - d_coll)))
    return prop, d_coll, d_prop, diff if np.isfinite(diff) else float("inf")


def distance_m(problem: RendezvousProblem, nu: np.ndarray, x: np.ndarray) -> np.ndarray:
    """Capture-point to payload distance (m) along a state history."""
    sc = problem.scenario
    geo = geometry.evaluate(sc.n, sc.capture_node, sc.rs, sc.rp, nu, x)
    return np.linalg.norm(geo["capture"] - geo["payload"], axis=0) * sc.reference_length_km * 1e3


def _physical_states(sc: Scenario, x: np.ndarray) -> dict[str, np.ndarray]:
    n = sc.n
    cols = {}
    for j in range(n):
        cols[f"length{j + 1}_km"] = x[n + j] * sc.reference_length_km
        cols[f"reel_rate{j + 1}_m_s"] = x[3 * n + j] * sc.speed_unit_m_s
    return cols


def verification_summary(problem: RendezvousProblem, sol: OCPSolution, prop: Propagation, diff: float) -> dict:
    """Largest propagated-vs-collocated differences and the verdict.

    *Verified*: IPOPT converged and the tensions exactly as transcribed (the interval
    polynomials) reproduce the collocated distance history within ``verify.tolerance_m``.
    *Realizable*: the same holds with the polynomials clipped to the tension bounds, i.e. with
    tensions a tether can apply; reported separately, because the open-loop dynamics are so
    sensitive that a brief excursion below the bound can move the path by kilometres."""
    sc = problem.scenario
    ok = prop.success and np.isfinite(diff)
    state_diff = float(np.max(np.abs(prop.x - sol.state_at(prop.t)))) if ok else float("inf")
    clipped = propagated_mismatch_m(problem, sol, prop.t, clip=True)[-1]
    return {
        "method": f"DOP853 rtol={sc.rtol:g} atol={sc.atol:g}, controls = transcription polynomials",
        "propagation_ok": bool(ok),
        "propagation_message": prop.message,
        "max_distance_diff_m": diff,
        "max_distance_diff_clipped_m": clipped,
        "max_state_diff": state_diff,
        "tolerance_m": sc.tolerance_m,
        "verified": bool(sol.success and ok and diff <= sc.tolerance_m),
        "realizable": bool(sol.success and ok and clipped <= sc.tolerance_m),
    }


def assemble_result(
    problem: RendezvousProblem,
    sol: OCPSolution,
    tr: Optional[Transcription] = None,
    propagation: Optional[tuple] = None,
) -> RendezvousResult:
    """Propagate ``sol`` independently, compute metrics, and pack everything as data.

    ``propagation``: the output of :func:`propagated_mismatch_m` for ``sol`` on the dense grid,
    if already computed (the refinement's last check), so it is not integrated twice."""
    sc, n = problem.scenario, problem.scenario.n
    nu = dense_grid(sc)
    t_min = sc.minutes(nu)
    prop, d_coll, d_prop, diff = propagation or propagated_mismatch_m(problem, sol, nu)
    x_coll = sol.state_at(nu)
    verification = verification_summary(problem, sol, prop, diff)
    names = state_names(n)
    u_names = [f"u{j}" for j in range(1, n + 1)]

    nodes = {"nu": sol.t_state, "time_min": sc.minutes(sol.t_state)}
    nodes.update(named_columns(names, sol.x))
    nodes.update(_physical_states(sc, sol.x))
    nodes["distance_m"] = distance_m(problem, sol.t_state, sol.x)

    controls = {"nu": sol.t_control, "time_min": sc.minutes(sol.t_control)}
    controls.update(named_columns(u_names, sol.u))
    controls.update({f"tension{j}_N": sol.u[j - 1] * sc.tension_unit_n for j in range(1, n + 1)})
    controls.update(named_columns([f"costate_{s}" for s in names], sol.costate))

    dense = {"nu": nu, "time_min": t_min, "distance_coll_m": d_coll, "distance_prop_m": d_prop}
    dense.update(named_columns(u_names, prop.u))
    dense.update(named_columns([f"{s}_coll" for s in names], x_coll))
    dense.update(named_columns([f"{s}_prop" for s in names], prop.x))

    metrics = {"collocated": history_metrics(sc, t_min, x_coll, prop.u, d_coll)}
    if prop.success:
        metrics["propagated"] = {"proximity": proximity_metrics(t_min, d_prop)}
    solver = {
        "success": sol.success,
        "status": sol.return_status,
        "iterations": sol.iterations,
        "setup_time_s": sol.setup_time,
        "solve_time_s": sol.solve_time,
        "n_variables": tr.n_variables if tr else None,
        "n_constraints": tr.n_constraints if tr else None,
    }
    summary = {
        "cost_nondim": sol.cost,
        "cost_km2_rad": sol.cost * sc.reference_length_km**2,
        "capture_node": sc.capture_node,
        "n_segments": n,
        "mass_ratios": np.asarray(sol.p, dtype=float).tolist(),
        "units": {
            "omega_rad_s": sc.omega,
            "time_unit_s": sc.time_unit_s,
            "speed_unit_m_s": sc.speed_unit_m_s,
            "tension_unit_N": sc.tension_unit_n,
            "length_unit_km": sc.reference_length_km,
        },
        "verification": verification,
        "costates": hamiltonian_check(problem.ocp, sol),
        "metrics": metrics,
    }
    mesh = {"scheme": sol.mesh.scheme, "breaks": list(sol.mesh.breaks), "degrees": list(sol.mesh.degrees)}
    return RendezvousResult(sc.to_dict(), solver, mesh, summary, nodes, controls, dense)


def result_solution(result: RendezvousResult) -> OCPSolution:
    """Rebuild the :class:`OCPSolution` of a (loaded) result, e.g. to warm-start or re-verify."""
    sc = Scenario.from_dict(result.scenario)
    n = sc.n
    mesh = Mesh(tuple(result.mesh["breaks"]), tuple(result.mesh["degrees"]), result.mesh["scheme"])
    names = state_names(n)
    x = np.vstack([result.nodes[s] for s in names])
    u = np.vstack([result.controls[f"u{j}"] for j in range(1, n + 1)])
    costate = np.vstack([result.controls[f"costate_{s}"] for s in names])
    return OCPSolution(
        mesh=mesh,
        t0=sc.nu_start_rad,
        tf=sc.nu_end_rad,
        x=x,
        u=u,
        p=np.asarray(result.summary["mass_ratios"], dtype=float),
        cost=result.summary["cost_nondim"],
        success=result.solver["success"],
        return_status=result.solver["status"],
        iterations=result.solver["iterations"],
        setup_time=result.solver["setup_time_s"],
        solve_time=result.solver["solve_time_s"],
        costate=costate,
    )
