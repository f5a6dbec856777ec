"""The ``tetheropt`` command line.

Exit codes: 0 success; 1 the NLP solver failed (IPOPT's status is printed); 2 bad input
(scenario, arguments, existing output folder); 3 solved but the independent propagation does
not confirm the solution (``verify.tolerance_m``).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Optional, Sequence

import numpy as np

from ..io.results import (
    OutputExistsError,
    RendezvousResult,
    load_result,
    prepare_output,
    save_result,
)
from ..tether.scenario import Scenario, ScenarioError, load_scenario
from .common import (
    EXIT_INPUT,
    EXIT_SOLVER,
    EXIT_UNVERIFIED,
    add_scenario_args,
    default_scenario_text,
    output_dir,
    scenario_from_args,
)

HINTS = {
    "Maximum_Iterations_Exceeded": "raise solver.max_iter, or start from another guess (guess.theta_rad)",
    "Infeasible_Problem_Detected": "check the bounds: tension_bounds, length_bounds_km, angle_bound_rad",
    "Restoration_Failed": "try another guess (guess.theta_rad / guess.lengths_km) or fewer nodes",
    "Error_In_Step_Computation": "try a multi-interval mesh (--intervals) or another guess",
}


def _write(result: RendezvousResult, out: Path, force: bool, plots: bool) -> None:
    save_result(result, out, force=force)
    if plots:
        from ..report.plots import plot_result

        for p in plot_result(load_result(out), out):
            print(f"figure          {p}")
    print(f"results         {out}/result.json, nodes.csv, controls.csv, dense.csv")


def cmd_solve(args: argparse.Namespace) -> int:
    from ..report.summary import summary_table
    from ..workflows.solve import solve_scenario

    sc = scenario_from_args(args)
    out = prepare_output(output_dir(args, sc, "solve"), args.force)
    refine = ", refined" if sc.refine else ""
    print(f"solving '{sc.name}' (capture {sc.capture}, {sc.intervals} x degree {sc.degree} {sc.scheme.upper()}{refine}) ...")
    result = solve_scenario(sc)
    print(summary_table(result))
    _write(result, out, True, not args.no_plots)
    if not result.converged:
        status = result.solver["status"]
        print(f"error: the NLP solver did not converge: IPOPT status {status}", file=sys.stderr)
        print(f"try: {HINTS.get(status, 'another guess, more nodes or a multi-interval mesh')}", file=sys.stderr)
        return EXIT_SOLVER
    if not result.verified:
        print("warning: the independent propagation does not confirm this solution (see verification)", file=sys.stderr)
        return EXIT_UNVERIFIED
    return 0


def cmd_simulate(args: argparse.Namespace) -> int:
    from ..workflows.simulate import (
        simulate_controls_csv,
        simulate_guess,
        simulate_result,
    )

    if args.result:
        result = simulate_result(load_result(args.result))
        sc = Scenario.from_dict(result.scenario)
    else:
        sc = scenario_from_args(args)
        result = simulate_controls_csv(sc, args.controls) if args.controls else simulate_guess(sc)
    out = prepare_output(output_dir(args, sc, "simulate"), args.force)
    prox = result.summary["metrics"]["propagated"]["proximity"]
    print(f"simulated '{sc.name}' ({result.summary['source']}), capture {sc.capture}")
    print(f"min distance    {prox['min_distance_m']:.3f} m")
    for k, v in prox.items():
        if k.startswith("minutes_below"):
            print(f"{k:24s}{v:.2f} min")
    save_result(result, out, force=True)
    if not args.no_plots:
        from ..report.plots import plot_distance, plot_positions

        loaded = load_result(out)
        print(f"figure          {plot_distance([loaded], out / 'distance.png')}")
        print(f"figure          {plot_positions(loaded, out / 'positions.png')}")
    print(f"results         {out}")
    return 0


def cmd_plot(args: argparse.Namespace) -> int:
    from ..report.plots import plot_distance, plot_tensions

    summary = _summary_path(args.results)
    if summary is not None:
        from ..report.tradeplots import plot_summary
        from ..studies.sweep import read_summary

        df, meta = read_summary(summary)
        for path in plot_summary(df, meta, args.out or summary.parent / "figures", args.force):
            print(f"figure          {path}")
        return 0
    if not args.out:
        raise ValueError("plot: --out is required for result folders")
    results = [load_result(p) for p in args.results]
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    for name, fn in (("distance", plot_distance), ("tensions", plot_tensions)):
        path = out / f"{name}.png"
        if path.exists() and not args.force:
            raise OutputExistsError(f"{path} exists; use --force to replace it")
        print(f"figure          {fn(results, path)}")
    return 0


def _summary_path(paths: Sequence[str]) -> Optional[Path]:
    """A sweep summary table (or a sweep folder holding one) given to ``plot``, else None."""
    if len(paths) != 1:
        return None
    p = Path(paths[0])
    if p.is_file() and p.suffix in (".parquet", ".sqlite", ".db"):
        return p
    if p.is_dir() and not (p / "result.json").exists():
        found = [p / n for n in ("summary.parquet", "summary.sqlite") if (p / n).is_file()]
        return found[0] if found else None
    return None


def cmd_sweep(args: argparse.Namespace) -> int:
    from .sweep import run_sweep_command

    return run_sweep_command(args)


def cmd_scenario(args: argparse.Namespace) -> int:
    text = default_scenario_text()
    if args.write:
        path = Path(args.write)
        if path.exists() and not args.force:
            raise OutputExistsError(f"{path} exists; use --force to replace it")
        from ..io.results import write_atomic_text

        write_atomic_text(path, text)
        print(f"wrote {path}")
    elif args.check:
        sc = load_scenario(args.check)
        print(f"{args.check}: valid scenario '{sc.name}', n = {sc.n}, capture mass {sc.capture_node}")
    else:
        print(text, end="")
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="tetheropt", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True)
    p = sub.add_parser("solve", help="solve the rendezvous optimal control problem, verify and plot it")
    add_scenario_args(p)
    p.add_argument("--refine", action="store_true", help="hp mesh refinement until the errors pass (mesh.refine)")
    p.set_defaults(func=cmd_solve)
    p = sub.add_parser("simulate", help="propagate a control history (or the fixed-length guess)")
    add_scenario_args(p, mesh=False)
    src = p.add_mutually_exclusive_group()
    src.add_argument("--result", help="re-propagate the controls of a saved result folder")
    src.add_argument("--controls", help="CSV with columns nu, u1..un (piecewise-linear in nu)")
    src.add_argument("--guess", action="store_true", help="the fixed-length guess (default)")
    p.set_defaults(func=cmd_simulate)
    p = sub.add_parser("plot", help="comparison figures from result folders, or trade curves from a sweep summary")
    p.add_argument("results", nargs="+", help="result folders, or one sweep summary (.parquet/.sqlite) or sweep folder")
    p.add_argument("--out", help="folder for the figures (required for result folders; default for a summary: "
                   "<summary folder>/figures)")
    p.add_argument("--force", action="store_true", help="replace existing figures")
    p.set_defaults(func=cmd_plot)
    from .studies import add_parsers as add_reproduce_parsers
    from .sweep import add_sweep_parser

    add_sweep_parser(sub, cmd_sweep)
    add_reproduce_parsers(sub)
    p = sub.add_parser("scenario", help="print, write or check a scenario file")
    p.add_argument("--write", help="write the default (note) scenario to this file")
    p.add_argument("--check", help="validate this scenario file")
    p.add_argument("--force", action="store_true", help="replace an existing file")
    p.set_defaults(func=cmd_scenario)
    return parser


def main(argv: Optional[Sequence[str]] = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return int(args.func(args))
    except (ScenarioError, OutputExistsError, FileNotFoundError, ValueError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_INPUT


if __name__ == "__main__":  # pragma: no cover
    np.seterr(all="ignore")
    sys.exit(main())
