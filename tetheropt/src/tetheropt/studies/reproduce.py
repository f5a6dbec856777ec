"""``tetheropt reproduce``, the runs: the note's two cases, refined and multi-started.

For each capture case (AM, tip) of the note's scenario this runs

1. the note's own discretisation (one LGL interval of degree 50, the fixed-length guess), and
2. a multi-start (:mod:`tetheropt.studies.multistart`) with hp mesh refinement enabled,

and saves every result. The report (:mod:`tetheropt.report.reproduction`) is drawn from the
saved results afterwards.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Optional

from ..io.results import RendezvousResult, load_result, prepare_output, save_result
from ..tether.scenario import Scenario
from .sweep import case_dir

#: settings of the refined multi-start runs (IPOPT iteration cap keeps a bad start short)
REFINED = {"mesh.refine": True, "solver.max_iter": 1000}


@dataclass
class CaseOutcome:
    """One capture case: the note's discretisation, the best verified multi-start run (both as
    loaded from their saved folders), the multi-start spread and rows, the wall time (s)."""

    capture: str
    note_n50: RendezvousResult
    best: Optional[RendezvousResult]
    spread: dict[str, Any]
    rows: list[dict[str, Any]]
    wall_time_s: float


@dataclass
class Reproduction:
    """Both capture cases and the run settings."""

    out: Path
    am: CaseOutcome
    tip: CaseOutcome
    total_s: float
    starts: int
    seed: int


def _solve_note_n50(sc: Scenario, out: Path) -> RendezvousResult:
    from ..workflows.solve import solve_scenario

    save_result(solve_scenario(sc), out, force=True)
    return load_result(out)


def run_case(capture: str, out: Path, backend, starts: int, seed: int) -> CaseOutcome:
    from .multistart import run_multistart

    t0 = time.perf_counter()
    sc = Scenario(capture=capture)
    note_n50 = _solve_note_n50(sc, out / f"note-n50-{capture}")
    ms = run_multistart(sc.updated(REFINED), out / f"multistart-{capture}", backend, starts, seed, progress=False)
    best = load_result(case_dir(out / f"multistart-{capture}", ms.best["case_id"])) if ms.best else None
    return CaseOutcome(capture, note_n50, best, ms.spread, ms.sweep.rows, time.perf_counter() - t0)


def run_reproduction(out: str | Path, backend, starts: int = 6, seed: int = 0, force: bool = False) -> Reproduction:
    """Run both cases into folder ``out`` (results saved there); the report is written separately."""
    out = prepare_output(out, force)
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    am = run_case("am", out, backend, starts, seed)
    tip = run_case("tip", out, backend, starts, seed)
    return Reproduction(out, am, tip, time.perf_counter() - t0, starts, seed)
