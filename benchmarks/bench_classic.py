"""Classic problems: value vs published reference, nodes, iterations and times (median of runs).

    python benchmarks/bench_classic.py [--repeats 5] [--no-meshes] [NAME ...]

A second table shows why the hypersensitive problem needs its mesh: the same problem on a
uniform mesh with the same node count, on one interval, on the fixed graded mesh, and (when
:mod:`tetheropt.ocp.refine` is present) hp-refined automatically from 10 x degree 4.
"""

from __future__ import annotations

import argparse
import time

from common import machine, repeat, table

from tetheropt.ocp.examples import PROBLEMS, get_problem, run_problem
from tetheropt.ocp.mesh import Mesh

COLUMNS = [
    ("problem", "title", ""),
    ("quantity", "quantity", ""),
    ("value", "value", "{:.10g}"),
    ("reference", "reference", "{:.10g}"),
    ("rel. error", "rel_error", "{:.1e}"),
    ("asserted", "tolerance", "{:.0e}"),
    ("nodes", "nodes", "{}"),
    ("intervals", "intervals", "{}"),
    ("iterations", "iterations", "{}"),
    ("setup s", "setup_s", "{:.3f}"),
    ("solve s", "solve_s", "{:.3f}"),
]


MESH_COLUMNS = [
    ("mesh", "mesh", ""),
    ("nodes", "nodes", "{}"),
    ("J", "value", "{:.10g}"),
    ("rel. error", "rel_error", "{:.1e}"),
    ("iterations", "iterations", "{}"),
    ("time s", "time_s", "{:.3f}"),
]


def hypersensitive_meshes() -> list[dict]:
    prob = get_problem("hypersensitive")
    n = prob.mesh.intervals
    rows = []
    for label, mesh in (
        (f"uniform {n} x 8", Mesh.uniform(n, 8)),
        (f"one interval x {prob.mesh.n_state_points - 1}", Mesh.uniform(1, prob.mesh.n_state_points - 1)),
        (f"graded {n} x 8 (the suite's)", prob.mesh),
    ):
        rows.append({**run_problem(prob, mesh=mesh), "mesh": label})
    try:
        from tetheropt.ocp.refine import RefineSettings, refine_mesh
    except ImportError:
        return rows
    start = time.perf_counter()
    ref = refine_mesh(prob.ocp, Mesh.uniform(10, 4), prob.guess,
                      RefineSettings(tol=1e-6, max_iterations=12, max_intervals=120, max_nodes=800))
    sol = ref.solution
    rows.append({
        "mesh": f"hp-refined from 10 x 4: {sol.mesh.intervals} intervals, {len(ref.history)} meshes",
        "nodes": sol.mesh.n_state_points,
        "value": sol.cost,
        "rel_error": abs(sol.cost - prob.reference) / prob.reference,
        "iterations": sum(int(h.get("nlp_iterations", 0)) for h in ref.history) or sol.iterations,
        "time_s": time.perf_counter() - start,
    })
    return rows


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("names", nargs="*", default=sorted(PROBLEMS))
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--no-meshes", action="store_true", help="skip the hypersensitive mesh table")
    args = ap.parse_args(argv)
    rows = [repeat(lambda n=n: run_problem(n), args.repeats) for n in args.names]
    print(f"# classic problems, median of {args.repeats} runs; {machine()}")
    print(table(rows, COLUMNS))
    for r in rows:
        print(f"- {r['title']}: {r['source']}")
    if not args.no_meshes:
        print(f"\n# hypersensitive (tf = 1000) on other meshes, one run each; reference {get_problem('hypersensitive').reference:.10g}")
        print(table(hypersensitive_meshes(), MESH_COLUMNS))
    return 0 if all(r["passed"] for r in rows) else 1


if __name__ == "__main__":
    raise SystemExit(main())
