"""tetheropt against Dymos on the same problems, in one process on the same machine.

    pip install -e './tetheropt[bench]'          # dymos + openmdao (optional extra)
    python benchmarks/bench_dymos.py [--repeats 3] [--dymos-repeats 3] [--segments 25]

Problems: the note's tether rendezvous (AM capture; model in ``dymos_tether.py``) and the
brachistochrone. tetheropt runs its LGL pseudospectral method (IPOPT, exact Hessian) on one
interval of degree 50 (the note's mesh) and on 5 intervals of degree 10; Dymos runs its
Gauss-Lobatto transcription with the same number of nodes (segments x order 3) under SLSQP
(IPOPT is not installable for OpenMDAO here: pyoptsparse is not on PyPI and cyipopt did not
build). Times are medians over repeats; "ratio" is Dymos' total wall time (set-up + solve)
over ours. Costs are each tool's own converged objective (the tether's in km^2 rad).
"""

from __future__ import annotations

import argparse
import time

from common import machine, repeat, table

COLUMNS = [
    ("problem", "problem", ""),
    ("tool", "tool", ""),
    ("transcription", "mesh", ""),
    ("nodes", "nodes", "{}"),
    ("setup s", "setup_s", "{:.3f}"),
    ("solve s", "solve_s", "{:.3f}"),
    ("total s", "total_s", "{:.3f}"),
    ("iterations", "iterations", "{}"),
    ("cost", "cost", "{:.6g}"),
    ("converged", "success", ""),
    ("Dymos / ours", "ratio", "{:.1f}x"),
]


def ours_tether(mesh) -> dict:
    from bench_tether import solve_once

    r = solve_once("am", mesh)
    return {**r, "success": r["status"] == "Solve_Succeeded"}


def dymos_tether(segments: int) -> dict:
    import dymos_tether as D

    from tetheropt.tether.rendezvous import build_problem
    from tetheropt.tether.scenario import load_scenario

    sc = load_scenario(None).updated({"tether.capture": "am"})
    p, setup = D.timed_setup(D.build_tether, build_problem(sc), segments, 3, maxiter=5000)
    r = D.run(p)
    return {**r, "setup_s": setup, "cost": r["cost"] * sc.reference_length_km**2}


def ours_classic(name: str, mesh) -> dict:
    from tetheropt.ocp.examples import run_problem

    r = run_problem(name, mesh=mesh)
    return {**r, "cost": r["value"]}


def dymos_brachistochrone(segments: int) -> dict:
    import dymos_tether as D

    p, setup = D.timed_setup(D.build_brachistochrone, segments, 3)
    r = D.run(p, D.brachistochrone_time)
    return {**r, "setup_s": setup}


def with_total(row: dict) -> dict:
    row["total_s"] = row["setup_s"] + row["solve_s"]
    return row


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=3, help="runs of each tetheropt case")
    ap.add_argument("--dymos-repeats", type=int, default=3, help="runs of each Dymos case")
    ap.add_argument("--segments", type=int, default=25, help="Dymos segments for the tether (nodes = 2 x segments + 1)")
    args = ap.parse_args(argv)
    try:
        import dymos  # noqa: F401
    except ImportError:
        print("dymos is not installed: pip install -e './tetheropt[bench]'")
        return 2
    from tetheropt.ocp.mesh import Mesh

    keys = ("setup_s", "solve_s")
    nodes = 2 * args.segments + 1
    rows = []
    t0 = time.perf_counter()
    dy = with_total(repeat(lambda: dymos_tether(args.segments), args.dymos_repeats, keys))
    dy.update(problem="tether (AM)", tool="Dymos + SLSQP", mesh=f"Gauss-Lobatto {args.segments} seg x order 3", nodes=nodes)
    for mesh in (Mesh.uniform(1, nodes - 1), Mesh.uniform((nodes - 1) // 10, 10)):
        r = with_total(repeat(lambda m=mesh: ours_tether(m), args.repeats, keys))
        r.update(problem="tether (AM)", tool="tetheropt + IPOPT", mesh=f"LGL {mesh.intervals} x {mesh.degrees[0]}")
        r["ratio"] = dy["total_s"] / r["total_s"]
        rows.append(r)
    rows.append(dy)
    dyb = with_total(repeat(lambda: dymos_brachistochrone(15), args.dymos_repeats, keys))
    dyb.update(problem="brachistochrone", tool="Dymos + SLSQP", mesh="Gauss-Lobatto 15 seg x order 3", nodes=31)
    rb = with_total(repeat(lambda: ours_classic("brachistochrone", Mesh.uniform(1, 30)), args.repeats, keys))
    rb.update(problem="brachistochrone", tool="tetheropt + IPOPT", mesh="LGL 1 x 30")
    rb["ratio"] = dyb["total_s"] / rb["total_s"]
    rows += [rb, dyb]
    print(f"\n# tetheropt vs Dymos, one process, {time.perf_counter() - t0:.0f} s in all; medians of "
          f"{args.repeats} (tetheropt) and {args.dymos_repeats} (Dymos) runs; {machine()}")
    print(table(rows, COLUMNS))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
