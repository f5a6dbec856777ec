"""Tether rendezvous (note scenario): NLP set-up and solve times, iterations and cost, per mesh.

    python benchmarks/bench_tether.py [--captures am tip] [--nodes 30 50 80 120] [--repeats 3]
                                      [--no-multi] [--refine]

For each capture and each node count N it times one LGL interval of degree N (the note's
method) and, unless ``--no-multi``, N/10 intervals of degree 10 (the same N + 1 state nodes).
``--refine`` adds the scenario's hp refinement (``mesh.refine = true``) from 5 x degree 6.
Every solve starts from the default fixed-length guess. Set-up is the time to build the NLP
(CasADi graph, derivatives, IPOPT instance), solve the time inside IPOPT; both are medians
over ``--repeats`` fresh builds. Costs are in km^2 rad.
"""

from __future__ import annotations

import argparse
import time

from common import machine, repeat, table

from tetheropt.ocp.mesh import Mesh
from tetheropt.ocp.transcription import Transcription
from tetheropt.tether.guess import fixed_length_guess
from tetheropt.tether.rendezvous import build_problem
from tetheropt.tether.scenario import load_scenario
from tetheropt.workflows.solve import ipopt_options

COLUMNS = [
    ("capture", "capture", ""),
    ("mesh", "mesh", ""),
    ("nodes", "nodes", "{}"),
    ("NLP vars", "n_variables", "{}"),
    ("graph", "symbolic", ""),
    ("setup s", "setup_s", "{:.3f}"),
    ("solve s", "solve_s", "{:.3f}"),
    ("iterations", "iterations", "{}"),
    ("cost km^2 rad", "cost", "{:.4g}"),
    ("IPOPT status", "status", ""),
]


def scenario(capture: str):
    """The note's scenario with its polynomial tensions (any uniform mesh; the flyable default's
    command grid would need its breaks in the mesh)."""
    return load_scenario(None).updated({"tether.capture": capture, "control.representation": "polynomial"})


def solve_once(capture: str, mesh: Mesh, ipopt: dict | None = None, symbolic: str = "auto") -> dict:
    sc = scenario(capture)
    problem = build_problem(sc, mesh)
    guess = fixed_length_guess(problem)
    tr = Transcription(problem.ocp, mesh, {**ipopt_options(sc), **(ipopt or {})}, symbolic=symbolic)
    sol = tr.solve(guess)
    return {
        "capture": capture,
        "mesh": f"{mesh.intervals} x {mesh.degrees[0]}",
        "nodes": mesh.n_state_points,
        "n_variables": tr.n_variables,
        "symbolic": tr.symbolic,
        "setup_s": tr.setup_time,
        "solve_s": sol.solve_time,
        "iterations": sol.iterations,
        "cost": sol.cost * sc.reference_length_km**2,
        "status": sol.return_status,
    }


def solve_refined(capture: str) -> dict:
    from tetheropt.workflows.solve import solve_scenario

    sc = scenario(capture).updated({"mesh.refine": True, "mesh.intervals": 5, "mesh.degree": 6})
    start = time.perf_counter()
    res = solve_scenario(sc)
    wall = time.perf_counter() - start
    hist = getattr(res, "history", None) or []
    its = sum(int(h.get("nlp_iterations", 0)) for h in hist) or res.solver["iterations"]
    degrees = res.mesh["degrees"]
    return {
        "capture": capture,
        "mesh": f"refined: {len(degrees)} int., N {min(degrees)}-{max(degrees)}",
        "nodes": sum(degrees) + 1,
        "n_variables": res.solver.get("n_variables"),
        "symbolic": "auto",
        "setup_s": None,
        "solve_s": wall,
        "iterations": its,
        "cost": res.summary["cost_km2_rad"],
        "status": f"{res.solver['status']}, {len(hist)} meshes",
    }


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--captures", nargs="+", default=["am", "tip"])
    ap.add_argument("--nodes", nargs="*", type=int, default=[30, 50, 80, 120], help="none: only --refine")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--no-multi", action="store_true", help="only the single-interval meshes")
    ap.add_argument("--single-max", type=int, default=None, metavar="N",
                    help="skip single intervals of degree above N (1 x 80 took 3000 iterations, 19 min)")
    ap.add_argument("--refine", action="store_true", help="also the hp-refined solve (one run, total wall time)")
    args = ap.parse_args(argv)
    rows = []
    for cap in args.captures:
        for n in args.nodes:
            meshes = [Mesh.uniform(1, n)] if args.single_max is None or n <= args.single_max else []
            if not args.no_multi and n % 10 == 0 and n > 10:
                meshes.append(Mesh.uniform(n // 10, 10))
            for mesh in meshes:
                rows.append(repeat(lambda m=mesh, c=cap: solve_once(c, m), args.repeats))
                print(table(rows[-1:], COLUMNS).splitlines()[-1], flush=True)
        if args.refine:
            rows.append(solve_refined(cap))
    print(f"\n# tether rendezvous, note scenario, median of {args.repeats} runs; {machine()}")
    print(table(rows, COLUMNS))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
