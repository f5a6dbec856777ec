"""``tetheropt sweep SPEC.toml``: the command-line side of :mod:`tetheropt.studies.sweep`.

Exit codes: 0 every case verified; 3 the sweep finished but some cases are not verified or
failed (see the summary's ``status``); 2 bad spec or arguments (the key is named, nothing
ran); 1 the backend failed (finished cases are kept); 130 interrupted (finished cases kept).
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

EXIT_BACKEND, EXIT_SOME_FAILED, EXIT_INTERRUPTED = 1, 3, 130


def add_sweep_parser(sub, func) -> None:
    p = sub.add_parser("sweep", help="run a design study: a grid of scenarios, one verified solve per case")
    p.add_argument("spec", help="sweep spec (TOML: [sweep], [set], [grid], [[cases]])")
    p.add_argument("--out", help="sweep folder (default: results/sweeps/<name>); rerun to resume")
    where = p.add_mutually_exclusive_group()
    where.add_argument("--workers", type=int, help="local worker processes (default: all cores)")
    where.add_argument("--scheduler", help="address of a running Dask scheduler, e.g. tcp://10.0.0.5:8786")
    p.add_argument("--retry-failed", action="store_true", help="also rerun finished cases that are not verified")
    p.add_argument("--format", choices=("parquet", "sqlite"), help="summary table format (overrides sweep.format)")
    p.add_argument("--dry-run", action="store_true", help="validate the spec and list the cases, run nothing")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument("--plots", action="store_true", help="draw the trade figures into <out>/figures at the end")
    p.set_defaults(func=func)


def run_sweep_command(args: argparse.Namespace) -> int:
    from ..studies.executors import make_backend
    from ..studies.sweep import (
        SweepError,
        finished_row,
        load_spec,
        require_sweep_extras,
        run_sweep,
    )

    require_sweep_extras()
    spec = load_spec(args.spec)  # a bad spec raises here, before anything runs
    out = Path(args.out) if args.out else Path("results") / "sweeps" / spec.name
    done = {c.id: finished_row(out, c) for c in spec.cases}
    n_done = sum(r is not None for r in done.values())
    n_failed = sum(r is not None and r["status"] != "verified" for r in done.values())
    print(f"sweep '{spec.name}': {len(spec.cases)} cases over {', '.join(spec.axes)}; {n_done} finished "
          f"({n_failed} not verified) in {out}")
    if spec.warm_start:
        print(f"warm start      along {spec.warm_start} (each case from its verified predecessor)")
    if args.dry_run:
        for c in spec.cases:
            row = done[c.id]
            state = row["status"] if row else "to run"
            coords = ", ".join(f"{k} = {v!r}" for k, v in c.coords.items())
            print(f"  {c.id}  {state:13s} {coords}")
        return 0
    backend = make_backend(args.workers, args.scheduler)
    start = time.perf_counter()
    try:
        print(f"backend         {backend.describe()}")
        report = run_sweep(spec, out, backend, args.retry_failed, not args.no_progress, args.format)
    except KeyboardInterrupt:
        print(f"interrupted: finished cases are kept in {out}; rerun the same command to resume", file=sys.stderr)
        return EXIT_INTERRUPTED
    except SweepError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_BACKEND
    finally:
        backend.close()
    wall = time.perf_counter() - start
    counts = {s: report.count(s) for s in ("verified", "unverified", "solver_failed", "error")}
    print(f"ran {report.ran} case(s), skipped {report.skipped} finished, in {wall:.1f} s wall time")
    print("status          " + ", ".join(f"{k} {v}" for k, v in counts.items()))
    print(f"summary         {report.summary}")
    print(f"cases           {out / 'cases'}/<case_id>/ (result.json, nodes.csv, controls.csv, dense.csv)")
    if args.plots:
        from ..report.tradeplots import plot_summary
        from ..studies.sweep import read_summary

        df, meta = read_summary(report.summary)
        for path in plot_summary(df, meta, out / "figures", force=True):
            print(f"figure          {path}")
    return 0 if report.failed == 0 else EXIT_SOME_FAILED
