"""Whole processes: ``tetheropt solve`` against the equivalent Dymos + IPOPT script, alternating.

    pip install -e './tetheropt[bench]'
    OMP_NUM_THREADS=1 python benchmarks/bench_process.py [--repeats 3] [--cases note multi refine]
        [--no-plots-too]

Each case is a pair of commands run as fresh processes (imports, build, solve, output and exit
all included), alternately ours then Dymos' in every repeat, so drifting machine load hits both
alike. The ratio is Dymos' median wall time over ours. Costs and statuses are parsed from
each process' output (km^2 rad).

* ``tetheropt solve --capture am ...`` does more than the Dymos script: it also propagates the
  optimum independently (verification), writes the result folder and, unless ``--no-plots``,
  the figures. ``--no-plots-too`` adds the ``--no-plots`` variant of each case.
* ``python benchmarks/dymos_tether.py --kind K --segments S --order O`` builds the same problem
  in Dymos (``dymos_tether.py``), runs IPOPT (``openmdao_ipopt.py``) and prints the cost.

Cases: ``note`` (the shipped scenario's 1 x LGL 50, beside Dymos Radau 10 x 5 and
Gauss-Lobatto 1 x order 51 on the same 51 nodes), ``multi`` (5 x LGR 10 beside Dymos Radau
5 x 10, the same scheme and nodes; 5 x LGL 10 beside Gauss-Lobatto 5 x order 11),
``refine`` (``tetheropt solve --refine`` beside Dymos Radau 5 x 10).
"""

from __future__ import annotations

import argparse
import os
import re
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from common import machine, table

HERE = Path(__file__).resolve().parent
DYMOS_SCRIPT = str(HERE / "dymos_tether.py")

#: case name -> [(label of ours, tetheropt solve arguments, [(label, Dymos arguments)...])]
CASES = {
    "note": [("1 x LGL 50 (shipped)", [], [("Radau 10 x 5", ["--kind", "radau", "--segments", "10", "--order", "5"]),
                                          ("Gauss-Lobatto 1 x 51", ["--kind", "gauss-lobatto", "--segments", "1",
                                                                    "--order", "51"])])],
    "multi": [
        ("5 x LGR 10", ["--intervals", "5", "--nodes", "10", "--scheme", "lgr"],
         [("Radau 5 x 10", ["--kind", "radau", "--segments", "5", "--order", "10"])]),
        ("5 x LGL 10", ["--intervals", "5", "--nodes", "10", "--scheme", "lgl"],
         [("Gauss-Lobatto 5 x 11", ["--kind", "gauss-lobatto", "--segments", "5", "--order", "11"])]),
    ],
    "refine": [("--refine", ["--refine"], [("Radau 5 x 10", ["--kind", "radau", "--segments", "5", "--order", "10"])])],
}

COLUMNS = [
    ("case", "case", ""),
    ("command", "command", ""),
    ("median s", "median_s", "{:.2f}"),
    ("min s", "min_s", "{:.2f}"),
    ("runs", "runs", "{}"),
    ("exit", "exit", ""),
    ("solver", "status", ""),
    ("cost km^2 rad", "cost", "{:.5g}"),
    ("Dymos / ours", "ratio", "{:.2f}x"),
]

COST = re.compile(r"cost J \(Eq\. 17\)\s+([-+0-9.eE]+) km\^2 rad")
STATUS = re.compile(r"^solver\s+(\S+?),? ", re.M)


def timed(cmd: list[str], cwd: str) -> dict:
    """Run ``cmd`` once; wall time, exit code, and the cost/status it printed."""
    start = time.perf_counter()
    proc = subprocess.run(cmd, cwd=cwd, capture_output=True, text=True, env=os.environ.copy())
    wall = time.perf_counter() - start
    out = proc.stdout
    cost, status = COST.search(out), STATUS.search(out)
    return {
        "wall": wall,
        "exit": proc.returncode,
        "cost": float(cost.group(1)) if cost else None,
        "status": status.group(1) if status else None,
        "stderr": proc.stderr[-400:],
    }


def summarise(case: str, label: str, runs: list[dict]) -> dict:
    walls = [r["wall"] for r in runs]
    return {
        "case": case,
        "command": label,
        "median_s": statistics.median(walls),
        "min_s": min(walls),
        "runs": len(runs),
        "exit": ",".join(sorted({str(r["exit"]) for r in runs})),
        "status": runs[-1]["status"],
        "cost": runs[-1]["cost"],
    }


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--cases", nargs="+", choices=sorted(CASES), default=["note", "multi", "refine"])
    ap.add_argument("--no-plots-too", action="store_true", help="also time tetheropt solve --no-plots")
    args = ap.parse_args(argv)
    try:
        import dymos_tether  # noqa: F401
    except ImportError as exc:
        print(f"Dymos peer unavailable ({exc}): pip install -e './tetheropt[bench]'")
        return 2
    script = Path(sys.executable).with_name("tetheropt")  # the console script of this environment
    exe = [str(script)] if script.exists() else [sys.executable, "-c", "from tetheropt.cli import main; raise SystemExit(main())"]
    rows = []
    start = time.perf_counter()
    with tempfile.TemporaryDirectory(prefix="tetheropt-bench-process-") as work:
        for case in args.cases:
            for label, ours_args, peers in CASES[case]:
                variants = [("tetheropt solve " + label, [])]
                if args.no_plots_too:
                    variants.append(("tetheropt solve " + label + " --no-plots", ["--no-plots"]))
                runs = {v[0]: [] for v in variants} | {f"Dymos {p[0]}": [] for p in peers}
                for rep in range(max(1, args.repeats)):
                    for name, extra in variants:
                        out = str(Path(work) / f"out-{case}-{rep}")
                        cmd = exe + ["solve", "--capture", "am", *ours_args, *extra, "--out", out, "--force"]
                        runs[name].append(timed(cmd, work))
                    for plabel, pargs in peers:
                        runs[f"Dymos {plabel}"].append(timed([sys.executable, DYMOS_SCRIPT, *pargs], work))
                    print(f"  {case} {label}: repeat {rep + 1} done", flush=True)
                ours_rows = [summarise(case, name, runs[name]) for name, _ in variants]
                base = ours_rows[0]["median_s"]
                rows += ours_rows
                for plabel, _ in peers:
                    r = summarise(case, f"Dymos {plabel}", runs[f"Dymos {plabel}"])
                    r["ratio"] = r["median_s"] / base
                    rows.append(r)
                for name, rs in runs.items():
                    if any(x["exit"] not in (0, 1, 3) for x in rs):
                        print(f"  {name}: unexpected exit; stderr tail: {rs[-1]['stderr']}", flush=True)
    print(f"\n# whole processes, alternating, medians of {args.repeats}; ratio = Dymos over `tetheropt solve`"
          f" (with figures) of the same case; {time.perf_counter() - start:.0f} s in all; {machine()}")
    print(table(rows, COLUMNS))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
