"""``tetheropt reproduce``, the runs: the note's two cases and its headline, read honestly.

For each capture case (AM, tip) of the note's scenario this runs

1. the **note replica**: the note's own discretisation (the shipped ``note-replica`` scenario:
   one LGL interval of degree 50, polynomial tensions, the fixed-length guess), judged as flown;
2. the **flyable default**: the default scenario (piecewise-constant tensions, 9 s commands);
3. a **multi-start with continuation** (:mod:`tetheropt.studies.multistart`) on the fine
   command grid :data:`FINE` (3 s commands, the grid of the multiple-shooting reference),
   every start continued from a solve at :data:`COARSE_PERIOD_S`;

and, for the AM capture, the note's headline ("< 1 m for over 9.5 min") under each honest
reading (:data:`READINGS`): Eq. (17) over the whole window; counted only after the transient
that Eq. (19) forces (``window.cost_rad``, the whole window still flown); with free initial
length rates. Every result is saved; the report (:mod:`tetheropt.report.reproduction`) is drawn
from the saved results afterwards.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Optional

from ..io.outputs import claim_study_folder
from ..io.results import RendezvousResult, load_result, save_result
from ..tether.scenario import Scenario, load_scenario
from ..workflows.progress import ProgressCallback, report
from .multistart import flat_scenario
from .sweep import case_dir, parse_spec, run_sweep

#: the fine command grid of the best-optimum search: 300 commands of 3.006 s over the window
FINE = {"control.period_s": 3.01}
#: every multi-start run is first solved with this command period (s), then continued onto FINE
COARSE_PERIOD_S = 9.0
#: changes to the shipped note replica (none: its 1 x LGL 50; the reduced test shrinks it)
REPLICA: dict[str, Any] = {}
#: per capture: changes for every flyable run. Tip: IPOPT's acceptable stop of the shipped
#: ``note-tip`` scenario (its optimum is degenerate: IPOPT creeps for thousands of iterations)
CAPTURE_SETTINGS: dict[str, dict[str, Any]] = {
    "am": {},
    "tip": {"solver.acceptable_tol": 1e-3, "solver.acceptable_obj_change_tol": 1e-5},
}
#: the honest readings of the note's headline (AM capture): label -> changes to FINE
READINGS: dict[str, dict[str, Any]] = {
    "full window (Eq. 17 as written)": {},
    "cost counted from nu = -0.132 (after the transient)": {"window.cost_rad": [-0.132, 0.5]},
    "cost counted from nu = -0.3 (after the transient)": {"window.cost_rad": [-0.3, 0.5]},
    "free initial length rates, full window": {"initial.length_rates": "free"},
}


@dataclass
class CaseOutcome:
    """One capture case: the note replica, the flyable default, the best verified multi-start
    run (all as loaded from their saved folders), the multi-start spread and rows, the wall time."""

    capture: str
    replica: RendezvousResult
    default: RendezvousResult
    best: Optional[RendezvousResult]
    spread: dict[str, Any]
    rows: list[dict[str, Any]]
    wall_time_s: float


@dataclass
class Reading:
    """One reading of the note's headline: its label, the scenario changes and the saved result."""

    label: str
    changes: dict[str, Any]
    result: Optional[RendezvousResult]
    status: str


@dataclass
class Reproduction:
    """Both capture cases, the readings of the headline and the run settings."""

    out: Path
    am: CaseOutcome
    tip: CaseOutcome
    total_s: float
    starts: int
    seed: int
    readings: list[Reading] = field(default_factory=list)


def _solve_saved(sc: Scenario, out: Path, progress: Optional[ProgressCallback] = None) -> RendezvousResult:
    from ..workflows.solve import solve_scenario

    if not (out / "result.json").is_file():  # resumable: a finished run is kept
        save_result(solve_scenario(sc, progress=progress), out, force=True)
    return load_result(out)


def run_case(
    capture: str, out: Path, backend, starts: int, seed: int, progress: Optional[ProgressCallback] = None
) -> CaseOutcome:
    """The replica, the flyable default and the multi-start of one capture case."""
    from .multistart import run_multistart

    t0 = time.perf_counter()
    report(progress, "reproduce", f"capture {capture}: the note replica (one LGL interval, degree 50, polynomial)")
    replica_sc = load_scenario("note-replica").updated({"tether.capture": capture, **REPLICA})
    replica = _solve_saved(replica_sc, out / f"note-replica-{capture}", progress)
    settings = CAPTURE_SETTINGS.get(capture, {})
    report(progress, "reproduce", f"capture {capture}: the flyable default")
    default = _solve_saved(Scenario(capture=capture).updated(settings), out / f"flyable-default-{capture}", progress)
    fine = Scenario(capture=capture).updated({**settings, **FINE})
    report(progress, "reproduce", f"capture {capture}: multi-start with continuation, {starts} start(s) on "
           f"{backend.describe()}")
    ms = run_multistart(fine, out / f"multistart-{capture}", backend, starts, seed,
                        progress=progress if progress is not None else False, coarse_period_s=COARSE_PERIOD_S)
    best = load_result(case_dir(out / f"multistart-{capture}", ms.best["case_id"])) if ms.best else None
    final = [r for r in ms.sweep.rows if r["final_grid"]]
    return CaseOutcome(capture, replica, default, best, ms.spread, final, time.perf_counter() - t0)


def run_readings(out: Path, backend) -> list[Reading]:
    """The AM headline under every reading of :data:`READINGS`, as one sweep (parallel, resumable)."""
    base = Scenario(capture="am").updated({**CAPTURE_SETTINGS["am"], **FINE})
    labels = list(READINGS)
    cases = [dict(READINGS[k]) or {"window.cost_rad": []} for k in labels]
    spec = parse_spec({"sweep": {"name": "readings-am"}, "set": flat_scenario(base), "cases": cases})
    swept = run_sweep(spec, out / "readings-am", backend, progress=False, kind="sweep")
    readings = []
    for row in sorted(swept.rows, key=lambda r: r["case_index"]):
        folder = case_dir(out / "readings-am", row["case_id"])
        result = load_result(folder) if (folder / "result.json").is_file() else None
        label = labels[row["case_index"]]
        readings.append(Reading(label, READINGS[label], result, row["status"]))
    return readings


def run_reproduction(
    out: str | Path,
    backend,
    starts: int = 6,
    seed: int = 0,
    force: bool = False,
    progress: Optional[ProgressCallback] = None,
) -> Reproduction:
    """Run both cases and the readings into folder ``out`` (results saved there); the report is
    written separately.

    ``force``: resume in an existing reproduction folder (finished runs are kept; refused without
    it; a folder that is not a reproduction folder of this tool is always refused). ``progress``:
    a callback for :class:`~tetheropt.workflows.progress.Progress` events (default: silent)."""
    out = claim_study_folder(out, "reproduce", resume=force)
    t0 = time.perf_counter()
    am = run_case("am", out, backend, starts, seed, progress)
    report(progress, "reproduce", "the headline under each reading (AM capture)")
    readings = run_readings(out, backend)
    tip = run_case("tip", out, backend, starts, seed, progress)
    return Reproduction(out, am, tip, time.perf_counter() - t0, starts, seed, readings)
