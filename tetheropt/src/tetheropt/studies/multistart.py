"""Multi-start: many local optima exist; solve from many starts and keep every result.

A multi-start is a sweep (:mod:`tetheropt.studies.sweep`) whose cases differ only in the starting
point: the fixed-length guess (common initial angle ``guess.theta_rad``, angle rate
``guess.theta_rate``, segment lengths ``guess.lengths_km``) and the initial mesh. Start 0 is
the scenario's own guess; start ``i > 0`` is drawn from ``numpy.random.default_rng([seed, i])``,
so a start is reproducible from the seed and its index alone (both recorded in the summary).
Every run is solved, verified by propagation (and refined where the scenario enables it), and
saved in its own folder; the sweep machinery makes the run parallel, resumable and atomic.
The best start is the *verified* run of lowest cost.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any, Optional, Sequence

import numpy as np

from ..tether.scenario import SECTIONS, Scenario
from .sweep import SweepReport, parse_spec, run_sweep

#: initial meshes tried by default, (intervals, degree)
DEFAULT_MESHES: tuple[tuple[int, int], ...] = ((5, 8), (10, 6), (4, 12))


@dataclass
class MultiStartReport:
    """All runs, the best verified one (or None) and the spread of the verified costs."""

    sweep: SweepReport
    best: Optional[dict[str, Any]]
    spread: dict[str, Any]


def draw_starts(sc: Scenario, count: int, seed: int, meshes: Sequence[tuple[int, int]] = DEFAULT_MESHES) -> list[dict]:
    """``count`` start specifications (scenario changes), reproducible from ``seed``."""
    if count < 1:
        raise ValueError(f"multi-start needs at least one start, got {count}")
    if not meshes:
        raise ValueError("multi-start needs at least one initial mesh")
    base_lengths = np.asarray(sc.guess_lengths()) * sc.reference_length_km
    starts = []
    for i in range(count):
        k, n = meshes[i % len(meshes)]
        start: dict[str, Any] = {"mesh.intervals": int(k), "mesh.degree": int(n)}
        if i > 0:
            rng = np.random.default_rng([seed, i])
            start["guess.theta_rad"] = float(rng.uniform(-0.4, 0.4) * sc.angle_bound_rad)
            start["guess.theta_rate"] = float(rng.uniform(-1.0, 1.0))
            start["guess.lengths_km"] = [float(v) for v in base_lengths * rng.uniform(0.8, 1.4, base_lengths.size)]
        start["multistart.seed"] = int(seed)
        start["multistart.start"] = i
        starts.append(start)
    return starts


def _flat_scenario(sc: Scenario) -> dict[str, Any]:
    data = sc.to_dict()
    return {f"{section}.{key}": data[section][key] for section, keys in SECTIONS.items() for key in keys}


def run_multistart(
    sc: Scenario,
    out: str | Path,
    backend,
    count: int = 8,
    seed: int = 0,
    meshes: Sequence[tuple[int, int]] = DEFAULT_MESHES,
    progress: bool = True,
) -> MultiStartReport:
    """Solve ``sc`` from ``count`` starts on ``backend`` (see :mod:`tetheropt.studies.executors`)."""
    starts = draw_starts(sc, count, seed, meshes)
    cases = [{k: v for k, v in s.items() if not k.startswith("multistart.")} for s in starts]
    spec = parse_spec(
        {
            "sweep": {"name": f"multistart-{sc.name}-{sc.capture}-seed{seed}"},
            "set": _flat_scenario(sc),
            "cases": cases,
        }
    )
    report = run_sweep(spec, out, backend, progress=progress)
    for row in report.rows:
        start = starts[row["case_index"]]
        row["seed"], row["start"] = start["multistart.seed"], start["multistart.start"]
    verified = [r for r in report.rows if r["status"] == "verified" and r["cost_km2_rad"] is not None]
    best = min(verified, key=lambda r: r["cost_km2_rad"]) if verified else None
    costs = np.array([r["cost_km2_rad"] for r in verified], dtype=float)
    spread = {
        "runs": len(report.rows),
        "verified": len(verified),
        "cost_km2_rad_min": float(costs.min()) if costs.size else None,
        "cost_km2_rad_median": float(np.median(costs)) if costs.size else None,
        "cost_km2_rad_max": float(costs.max()) if costs.size else None,
        "minutes_below_1m_range": (
            [float(min(r["minutes_below_1m"] for r in verified)), float(max(r["minutes_below_1m"] for r in verified))]
            if verified
            else None
        ),
    }
    return MultiStartReport(report, best, spread)
