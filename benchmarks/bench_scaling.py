"""Scaling: solve time, iterations and cost against total nodes, tetheropt beside Dymos + IPOPT.

    pip install -e './tetheropt[bench]'          # dymos, openmdao, cyipopt-wheels (optional extra)
    OMP_NUM_THREADS=1 python benchmarks/bench_scaling.py [--nodes 50 100 200 500 1000 2000]
        [--degree 10] [--schemes lgl lgr] [--dymos radau gauss-lobatto] [--repeats 1]
        [--dymos-max-nodes 2000] [--max-wall 1800] [--figure docs/figures/performance/scaling.png]
        [--jsonl rows.jsonl]

The note's scenario, AM capture, every solve from the default fixed-length guess. For each
target node count ``n`` the mesh is ``K x N`` with ``N = --degree`` and ``K = round(n / N)``
(``K N + 1`` state nodes):

* tetheropt, LGL ``K x N`` and LGR ``K x N`` (IPOPT, exact Hessian, the package's options);
* Dymos Radau, ``K`` segments of order ``N``: the same LGR nodes and the same scheme as
  tetheropt's LGR mesh;
* Dymos Gauss-Lobatto, ``K`` segments of order ``N + 1``: the same LGL nodes as tetheropt's
  LGL mesh (``N`` even), Dymos' own scheme on them.

Dymos runs under IPOPT through :mod:`openmdao_ipopt` (limited-memory Hessian, sparse coloured
Jacobian) with tetheropt's ``tol``, ``acceptable_tol``, ``max_iter`` and ``linear_solver``.
Times: ``total`` is the whole solve (tetheropt: NLP build + IPOPT; Dymos: problem set-up,
total coloring, IPOPT and the final evaluation), ``solve`` is the time inside IPOPT (with the
function and derivative evaluations it calls). Times are medians over ``--repeats`` fresh
builds. Ratios are Dymos' time over tetheropt's on the same nodes, measured in this run:
Radau / LGR (same scheme) and Gauss-Lobatto / LGL (same nodes). Costs are in km^2 rad; a
ratio is marked when either side did not converge. ``--max-wall`` caps each IPOPT run
(IPOPT's ``max_wall_time``), so a run that would not converge ends with that status.
"""

from __future__ import annotations

import argparse
import json
import statistics
import time
from pathlib import Path

from common import machine, table

from tetheropt.ocp.mesh import Mesh
from tetheropt.ocp.problem import SCALINGS
from tetheropt.ocp.transcription import Transcription
from tetheropt.tether.guess import fixed_length_guess
from tetheropt.tether.rendezvous import build_problem
from tetheropt.tether.scenario import load_scenario
from tetheropt.workflows.solve import ipopt_options

ROOT = Path(__file__).resolve().parents[1]
DEFAULT_FIGURE = ROOT / "docs" / "figures" / "performance" / "scaling.png"

#: statuses counted as converged (IPOPT's success and acceptable levels)
CONVERGED = ("Solve_Succeeded", "Solved_To_Acceptable_Level")

#: the Dymos transcription measured beside each tetheropt scheme (same nodes)
PEER = {"lgr": "radau", "lgl": "gauss-lobatto"}

COLUMNS = [
    ("tool", "tool", ""),
    ("transcription", "mesh", ""),
    ("NLP scaling", "scaling", ""),
    ("nodes", "nodes", "{}"),
    ("NLP vars", "n_variables", "{}"),
    ("total s", "total_s", "{:.3f}"),
    ("solve s", "solve_s", "{:.3f}"),
    ("iterations", "iterations", "{}"),
    ("ms / iteration", "ms_per_iteration", "{:.1f}"),
    ("cost km^2 rad", "cost", "{:.5g}"),
    ("status", "status", ""),
    ("Dymos: max constraint violation (scaled)", "violation", "{:.1e}"),
]

RATIO_COLUMNS = [
    ("nodes", "nodes", "{}"),
    ("pair (Dymos / ours)", "pair", ""),
    ("total ratio", "total_ratio", "{:.2f}x"),
    ("solve ratio", "solve_ratio", "{:.2f}x"),
    ("per-iteration ratio", "iter_ratio", "{:.2f}x"),
    ("iterations (Dymos, ours)", "iters", ""),
    ("cost Dymos", "cost_dymos", "{:.5g}"),
    ("cost ours", "cost_ours", "{:.5g}"),
    ("both converged", "both", ""),
]


def scenario():
    """The note's scenario, AM capture, polynomial tensions (the representation Dymos' controls
    have, on any uniform mesh)."""
    return load_scenario(None).updated({"tether.capture": "am", "control.representation": "polynomial"})


def ours(mesh: Mesh, max_wall: float, max_iter: int | None = None, scaling: str | None = None) -> dict:
    """One fresh tetheropt build and solve of ``mesh`` (``scaling``: default the problem's)."""
    sc = scenario()
    problem = build_problem(sc, mesh)
    guess = fixed_length_guess(problem)
    opts = {**ipopt_options(sc), "max_wall_time": max_wall}
    if max_iter is not None:
        opts["max_iter"] = max_iter
    tr = Transcription(problem.ocp, mesh, opts, scaling=scaling)
    sol = tr.solve(guess)
    return {
        "tool": "tetheropt",
        "scheme": mesh.scheme,
        "mesh": f"{mesh.scheme.upper()} {mesh.intervals} x {mesh.degrees[0]}",
        "nodes": mesh.n_state_points,
        "n_variables": tr.n_variables,
        "scaling": tr.scaling,
        "setup_s": tr.setup_time,
        "solve_s": sol.solve_time,
        "total_s": tr.setup_time + sol.solve_time,
        "iterations": sol.iterations,
        "cost": sol.cost * sc.reference_length_km**2,
        "status": sol.return_status,
    }


def dymos(kind: str, segments: int, degree: int, max_wall: float, max_iter: int | None = None) -> dict:
    """One fresh Dymos build and run on the nodes of tetheropt's ``segments x degree`` mesh."""
    import dymos_tether as D

    sc = scenario()
    order = degree if kind == "radau" else degree + 1
    p, setup = D.timed_setup(D.build_tether, build_problem(sc), segments, order, kind,
                             max_iter=max_iter, ipopt={"max_wall_time": max_wall})
    r = D.run(p)
    return {
        "tool": "Dymos",
        "scheme": kind,
        "mesh": f"{'Radau' if kind == 'radau' else 'Gauss-Lobatto'} {segments} seg x order {order}",
        "nodes": D.node_count(kind, segments, order),
        "n_variables": r["n_variables"],
        "setup_s": setup + r["coloring_s"],
        "solve_s": r["ipopt_s"],
        "total_s": setup + r["solve_s"],
        "iterations": r["iterations"],
        "cost": r["cost"] * sc.reference_length_km**2,
        "status": r["status"],
        "violation": r["constraint_violation"],
    }


def median_row(runs: list[dict]) -> dict:
    out = dict(runs[0])
    for key in ("setup_s", "solve_s", "total_s"):
        out[key] = statistics.median(r[key] for r in runs)
    out["repeats"] = len(runs)
    out["ms_per_iteration"] = 1e3 * out["solve_s"] / max(1, out["iterations"])
    return out


def ratios(rows: list[dict]) -> list[dict]:
    """Dymos over tetheropt per node count, for each scheme pair present in ``rows``."""
    out = []
    peers = {(r["scheme"], r["nodes"]): r for r in rows if r["tool"] == "Dymos"}
    for r in sorted((r for r in rows if r["tool"] == "tetheropt"), key=lambda r: (r["nodes"], r["scheme"])):
        nodes = r["nodes"]
        d = peers.get((PEER[r["scheme"]], nodes))
        if d is None:
            continue
        both = d["status"] in CONVERGED and r["status"] in CONVERGED
        out.append({
            "nodes": nodes,
            "pair": f"{d['mesh']} / {r['mesh']}" + (f" ({r['scaling']})" if r.get("scaling") else ""),
            "total_ratio": d["total_s"] / r["total_s"],
            "solve_ratio": d["solve_s"] / r["solve_s"],
            "iter_ratio": d["ms_per_iteration"] / r["ms_per_iteration"],
            "iters": f"{d['iterations']}, {r['iterations']}",
            "cost_dymos": d["cost"],
            "cost_ours": r["cost"],
            "both": "yes" if both else f"no ({d['status'] if d['status'] not in CONVERGED else r['status']})",
        })
    return out


def figure(rows: list[dict], path: Path) -> None:
    """Log-log solve time against nodes (both tools) and iterations against nodes."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (ax_t, ax_i) = plt.subplots(1, 2, figsize=(11, 4.2))
    groups = sorted({(r["tool"], r["scheme"], r.get("scaling")) for r in rows}, key=lambda g: (g[0] != "tetheropt", g))
    marks = {"lgl": "o-", "lgr": "s-", "radau": "^--", "gauss-lobatto": "v--"}
    for i, key in enumerate(groups):
        tool, scheme, scaling = key
        name = {"lgl": "LGL", "lgr": "LGR", "radau": "Radau", "gauss-lobatto": "Gauss-Lobatto"}[scheme]
        label = f"tetheropt {name}" + (f" ({scaling})" if scaling else "") if tool == "tetheropt" else f"Dymos {name} + IPOPT"
        color, fmt = f"C{i}", marks[scheme]
        sel = sorted((r for r in rows if (r["tool"], r["scheme"], r.get("scaling")) == key), key=lambda r: r["nodes"])
        if not sel:
            continue
        n = [r["nodes"] for r in sel]
        ax_t.plot(n, [r["total_s"] for r in sel], fmt, color=color, label=label)
        ax_i.plot(n, [r["iterations"] for r in sel], fmt, color=color, label=label)
        bad = [r for r in sel if r["status"] not in CONVERGED]
        for ax, k in ((ax_t, "total_s"), (ax_i, "iterations")):
            ax.plot([r["nodes"] for r in bad], [r[k] for r in bad], "x", color="k", ms=9, mew=2)
    ns = sorted({r["nodes"] for r in rows})
    if len(ns) > 1:
        ref = [r for r in rows if r["tool"] == "tetheropt" and r["nodes"] == ns[0]]
        if ref:
            t0 = min(r["total_s"] for r in ref)
            ax_t.plot(ns, [t0 * n / ns[0] for n in ns], ":", color="0.5",
                      label=f"linear growth from tetheropt at {ns[0]} nodes")
    ax_t.set(xscale="log", yscale="log", xlabel="state nodes", ylabel="whole solve time (s)",
             title="Solve time (build + IPOPT; at x: time to the cap)")
    ax_i.set(xscale="log", yscale="log", xlabel="state nodes", ylabel="IPOPT iterations",
             title="Iterations (x: not converged)")
    for ax in (ax_t, ax_i):
        ax.grid(True, which="both", alpha=0.3)
    ax_t.legend(fontsize=8)
    degrees = sorted({int(r["mesh"].split("x")[-1]) for r in rows if r["tool"] == "tetheropt"})
    fig.suptitle("Note scenario, AM capture, default guess; K x N meshes, N = " + ", ".join(map(str, degrees))
                 + "; (scaling) = tetheropt's NLP scaling; x = IPOPT did not converge (iteration or wall-time cap)",
                 fontsize=9)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(".tmp.png")
    fig.savefig(tmp, dpi=120)
    plt.close(fig)
    tmp.replace(path)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--nodes", nargs="+", type=int, default=[50, 100, 200, 500, 1000, 2000])
    ap.add_argument("--degree", type=int, default=10, help="N of the K x N meshes (even, for Gauss-Lobatto)")
    ap.add_argument("--schemes", nargs="+", choices=("lgl", "lgr"), default=["lgl", "lgr"])
    ap.add_argument("--dymos", nargs="*", choices=("radau", "gauss-lobatto"), default=["radau", "gauss-lobatto"],
                    help="Dymos transcriptions (none: tetheropt only)")
    ap.add_argument("--repeats", type=int, default=1)
    ap.add_argument("--scaling", choices=SCALINGS, default=None,
                    help="tetheropt's NLP scaling (default: the problem's, 'derived' for the tether)")
    ap.add_argument("--dymos-max-nodes", type=int, default=None, help="skip Dymos above this node count")
    ap.add_argument("--max-wall", type=float, default=1800.0, help="IPOPT max_wall_time per run, s")
    ap.add_argument("--max-iter", type=int, default=None, help="IPOPT max_iter (default: the scenario's, 3000)")
    ap.add_argument("--figure", type=Path, default=DEFAULT_FIGURE, help="'-': no figure")
    ap.add_argument("--jsonl", type=Path, default=None, help="also append every row to this file")
    ap.add_argument("--from-jsonl", type=Path, nargs="+", default=None, metavar="JSONL",
                    help="measure nothing: print the tables and draw the figure from saved rows (later files win)")
    args = ap.parse_args(argv)
    if args.from_jsonl:
        return report(load_rows(args.from_jsonl), args.figure, "saved rows: " + ", ".join(map(str, args.from_jsonl)))
    if args.dymos:
        try:
            import dymos_tether  # noqa: F401
            from openmdao_ipopt import ipopt_available
        except ImportError as exc:
            print(f"Dymos peer unavailable ({exc}): pip install -e './tetheropt[bench]'")
            return 2
        if not ipopt_available():
            print("cyipopt is not installed: pip install cyipopt-wheels")
            return 2
        if "gauss-lobatto" in args.dymos and args.degree % 2:
            print("--degree must be even for Dymos Gauss-Lobatto (order = degree + 1 must be odd)")
            return 2
    rows: list[dict] = []
    start = time.perf_counter()

    def record(row: dict) -> None:
        rows.append(row)
        print(table([row], COLUMNS).splitlines()[-1], flush=True)
        if args.jsonl:
            with open(args.jsonl, "a") as fh:
                fh.write(json.dumps(row) + "\n")

    for n in args.nodes:
        k = max(1, round(n / args.degree))
        for scheme in args.schemes:
            mesh = Mesh.uniform(k, args.degree, scheme)
            record(median_row([ours(mesh, args.max_wall, args.max_iter, args.scaling)
                               for _ in range(max(1, args.repeats))]))
            kind = PEER[scheme]
            if kind in (args.dymos or []) and (args.dymos_max_nodes is None or mesh.n_state_points <= args.dymos_max_nodes):
                record(median_row([dymos(kind, k, args.degree, args.max_wall, args.max_iter)
                                   for _ in range(max(1, args.repeats))]))
    return report(rows, args.figure, f"medians of {args.repeats} run(s), {time.perf_counter() - start:.0f} s in all; "
                  f"{machine()}")


def load_rows(paths: list[Path]) -> list[dict]:
    """Rows saved with ``--jsonl``; a later row replaces an earlier one of the same tool, scheme,
    NLP scaling and nodes."""
    rows: dict[tuple, dict] = {}
    for path in paths:
        for line in Path(path).read_text().splitlines():
            if line.strip():
                r = json.loads(line)
                rows[(r["tool"], r["scheme"], r.get("scaling"), r["nodes"])] = r
    return sorted(rows.values(), key=lambda r: (r["nodes"], r["tool"] != "tetheropt", r["scheme"]))


def report(rows: list[dict], fig: Path, note: str) -> int:
    """Print the rows and the Dymos / tetheropt ratios; draw the figure unless ``fig`` is '-'."""
    print(f"\n# scaling, note scenario (AM), default guess; {note}")
    print(table(rows, COLUMNS))
    rat = ratios(rows)
    if rat:
        same = "same run" if not note.startswith("saved rows") else "rows from the saved files: a pair may span two runs"
        print(f"\n# Dymos / tetheropt, same nodes, {same}")
        print(table(rat, RATIO_COLUMNS))
    if str(fig) != "-":
        figure(rows, fig)
        print(f"\nfigure: {fig}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
