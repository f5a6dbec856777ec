"""Pieces every ``tetheropt`` sub-command shares: exit codes, scenario options, output folders.

Exit codes: 0 success; 1 the NLP solver failed (IPOPT's status is printed); 2 bad input
(scenario, arguments, existing output folder); 3 solved but the independent propagation does
not confirm the solution (``verify.tolerance_m``).
"""

from __future__ import annotations

import argparse
from importlib import resources
from pathlib import Path

from ..tether.scenario import Scenario, load_scenario

EXIT_SOLVER, EXIT_INPUT, EXIT_UNVERIFIED = 1, 2, 3


def default_scenario_text() -> str:
    """The shipped note scenario (TOML)."""
    return resources.files("tetheropt.tether").joinpath("scenarios/note.toml").read_text()


def scenario_from_args(args: argparse.Namespace) -> Scenario:
    """The scenario file named on the command line (or the note's) with the option overrides."""
    sc = load_scenario(args.scenario)
    changes = {}
    if getattr(args, "capture", None):
        changes["tether.capture"] = args.capture
    if getattr(args, "nodes", None):
        changes["mesh.degree"] = args.nodes
    if getattr(args, "intervals", None):
        changes["mesh.intervals"] = args.intervals
    if getattr(args, "scheme", None):
        changes["mesh.scheme"] = args.scheme
    if getattr(args, "refine", False):
        changes["mesh.refine"] = True
    return sc.updated(changes) if changes else sc


def output_dir(args: argparse.Namespace, sc: Scenario, kind: str) -> Path:
    """``--out``, or ``results/<scenario name>-<kind>-<capture>``."""
    if args.out:
        return Path(args.out)
    return Path("results") / f"{sc.name}-{kind}-{sc.capture}"


def add_scenario_args(p: argparse.ArgumentParser, mesh: bool = True) -> None:
    """The scenario argument and the options that override its keys (``mesh``: the mesh options)."""
    p.add_argument("scenario", nargs="?", help="scenario TOML file (default: the note's scenario)")
    p.add_argument("--capture", help="capture mass: tip, am, or an index 1..n (overrides tether.capture)")
    if mesh:
        p.add_argument("--nodes", type=int, help="polynomial degree N per interval (overrides mesh.degree)")
        p.add_argument("--intervals", type=int, help="number of mesh intervals (overrides mesh.intervals)")
        p.add_argument("--scheme", choices=("lgl", "lgr"), help="collocation scheme (overrides mesh.scheme)")
    p.add_argument("--out", help="output folder (default: results/<name>-<command>-<capture>)")
    p.add_argument("--force", action="store_true", help="replace an existing output folder")
    p.add_argument("--no-plots", action="store_true", help="write data only, no PNG figures")
