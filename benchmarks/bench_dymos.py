"""tetheropt against Dymos + IPOPT on the same problems, in one process on the same machine.

    pip install -e './tetheropt[bench]'          # dymos, openmdao, cyipopt-wheels (optional extra)
    python benchmarks/bench_dymos.py [--repeats 3] [--dymos-repeats 1] [--max-wall 900]

Problems: the note's tether rendezvous (AM capture; model in ``dymos_tether.py``) and the
brachistochrone. tetheropt runs its pseudospectral method (IPOPT, exact Hessian) on the
note's mesh (one LGL interval of degree 50) and on multi-interval LGL and LGR meshes; beside
each, Dymos on the same nodes: Gauss-Lobatto (``order = N + 1``) beside LGL, Radau (the same
scheme) beside LGR, under IPOPT through ``openmdao_ipopt.py`` (limited-memory Hessian, sparse
coloured Jacobian, tetheropt's tolerances). Times are medians over repeats; "ratio" is Dymos'
total wall time (set-up + solve) over ours. Costs are each tool's own objective (the tether's
in km^2 rad); "converged" is IPOPT's success or acceptable level.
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
    return {**r, "success": r["status"] in ("Solve_Succeeded", "Solved_To_Acceptable_Level")}


def dymos_tether(kind: str, segments: int, order: int, max_wall: float) -> dict:
    import dymos_tether as D

    from tetheropt.tether.rendezvous import build_problem
    from tetheropt.tether.scenario import load_scenario

    sc = load_scenario(None).updated({"tether.capture": "am"})
    p, setup = D.timed_setup(D.build_tether, build_problem(sc), segments, order, kind,
                             ipopt={"max_wall_time": max_wall})
    r = D.run(p)
    return {**r, "setup_s": setup, "cost": r["cost"] * sc.reference_length_km**2}


def ours_classic(name: str, mesh) -> dict:
    from tetheropt.ocp.examples import run_problem

    r = run_problem(name, mesh=mesh)
    return {**r, "cost": r["value"]}


def dymos_brachistochrone(segments: int) -> dict:
    import dymos_tether as D

    p, setup = D.timed_setup(D.build_brachistochrone, segments, 3, "gauss-lobatto")
    r = D.run(p, D.brachistochrone_time)
    return {**r, "setup_s": setup}


def with_total(row: dict) -> dict:
    row["total_s"] = row["setup_s"] + row["solve_s"]
    return row


#: tether pairs on the same nodes: (tetheropt scheme, intervals, degree) beside (Dymos kind, segments, order)
TETHER_PAIRS = [
    (("lgl", 1, 50), ("gauss-lobatto", 1, 51)),  # the note's mesh; Dymos' Gauss-Lobatto on the same 51 nodes
    (("lgl", 5, 10), ("gauss-lobatto", 5, 11)),
    (("lgr", 5, 10), ("radau", 5, 10)),  # the same scheme and nodes
    (("lgr", 10, 5), ("radau", 10, 5)),
]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=3, help="runs of each tetheropt case")
    ap.add_argument("--dymos-repeats", type=int, default=1, help="runs of each Dymos case")
    ap.add_argument("--max-wall", type=float, default=900.0, help="IPOPT max_wall_time of each Dymos run, s")
    args = ap.parse_args(argv)
    try:
        import dymos_tether  # noqa: F401
    except ImportError as exc:
        print(f"Dymos peer unavailable ({exc}): pip install -e './tetheropt[bench]'")
        return 2
    from tetheropt.ocp.mesh import Mesh

    keys = ("setup_s", "solve_s")
    rows = []
    t0 = time.perf_counter()
    for (scheme, k, n), (kind, seg, order) in TETHER_PAIRS:
        mesh = Mesh.uniform(k, n, scheme)
        r = with_total(repeat(lambda m=mesh: ours_tether(m), args.repeats, keys))
        r.update(problem="tether (AM)", tool="tetheropt + IPOPT", mesh=f"{scheme.upper()} {k} x {n}")
        dy = with_total(repeat(lambda: dymos_tether(kind, seg, order, args.max_wall), args.dymos_repeats, keys))
        name = "Radau" if kind == "radau" else "Gauss-Lobatto"
        dy.update(problem="tether (AM)", tool="Dymos + IPOPT", mesh=f"{name} {seg} seg x order {order}",
                  nodes=dymos_tether_nodes(kind, seg, order))
        r["ratio"] = dy["total_s"] / r["total_s"]
        rows += [r, dy]
        print(table(rows[-2:], COLUMNS).split("\n", 2)[-1], flush=True)
    dyb = with_total(repeat(lambda: dymos_brachistochrone(15), args.dymos_repeats, keys))
    dyb.update(problem="brachistochrone", tool="Dymos + IPOPT", mesh="Gauss-Lobatto 15 seg x order 3", nodes=31)
    rb = with_total(repeat(lambda: ours_classic("brachistochrone", Mesh.uniform(1, 30)), args.repeats, keys))
    rb.update(problem="brachistochrone", tool="tetheropt + IPOPT", mesh="LGL 1 x 30")
    rb["ratio"] = dyb["total_s"] / rb["total_s"]
    rows += [rb, dyb]
    print(f"\n# tetheropt vs Dymos + IPOPT, one process, {time.perf_counter() - t0:.0f} s in all; medians of "
          f"{args.repeats} (tetheropt) and {args.dymos_repeats} (Dymos) runs; {machine()}")
    print(table(rows, COLUMNS))
    return 0


def dymos_tether_nodes(kind: str, segments: int, order: int) -> int:
    import dymos_tether as D

    return D.node_count(kind, segments, order)


if __name__ == "__main__":
    raise SystemExit(main())
