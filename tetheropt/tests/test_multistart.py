"""Multi-start and the reproduction report (reduced: few starts, the real pipeline)."""

import numpy as np
import pytest

from tetheropt.io.results import load_result
from tetheropt.studies.executors import LocalBackend
from tetheropt.studies.multistart import draw_starts, run_multistart
from tetheropt.studies.sweep import case_dir
from tetheropt.tether.scenario import Scenario


def test_starts_are_reproducible_from_seed_and_index():
    sc = Scenario()
    a, b = draw_starts(sc, 5, seed=3), draw_starts(sc, 5, seed=3)
    assert a == b and draw_starts(sc, 5, seed=4)[1:] != a[1:]
    assert "guess.theta_rad" not in a[0]  # start 0 is the scenario's own guess
    assert all(abs(s["guess.theta_rad"]) < sc.angle_bound_rad for s in a[1:])
    assert draw_starts(sc, 6, seed=3)[:5] == a  # adding starts keeps the earlier ones
    with pytest.raises(ValueError):
        draw_starts(sc, 0, seed=1)


def test_multistart_keeps_every_run_and_picks_best_verified(tmp_path):
    sc = Scenario().updated({"solver.max_iter": 500})
    with LocalBackend(2) as backend:
        rep = run_multistart(sc, tmp_path / "ms", backend, count=3, seed=1, meshes=((5, 6),), progress=False)
    rows = rep.sweep.rows
    assert len(rows) == 3 and sorted(r["start"] for r in rows) == [0, 1, 2]
    for r in rows:  # every run has its own saved, loadable result
        assert (case_dir(tmp_path / "ms", r["case_id"]) / "result.json").is_file()
    verified = [r for r in rows if r["status"] == "verified"]
    assert rep.best is not None and rep.best["cost_km2_rad"] == min(r["cost_km2_rad"] for r in verified)
    assert rep.spread["runs"] == 3 and rep.spread["verified"] == len(verified)
    best = load_result(case_dir(tmp_path / "ms", rep.best["case_id"]))
    assert best.verified and np.isclose(best.summary["cost_km2_rad"], rep.best["cost_km2_rad"])
    # rerunning resumes: nothing is solved again
    with LocalBackend(1) as backend:
        again = run_multistart(sc, tmp_path / "ms", backend, count=3, seed=1, meshes=((5, 6),), progress=False)
    assert again.sweep.ran == 0 and again.sweep.skipped == 3


def test_reproduce_report_reduced(tmp_path):
    """One start per case: the real pipeline (note N = 50 runs, refined multi-start, report)."""
    from tetheropt.report.reproduction import write_report
    from tetheropt.studies.reproduce import run_reproduction

    with LocalBackend(2) as backend:
        path = write_report(run_reproduction(tmp_path / "rep", backend, starts=1, seed=0))
    text = path.read_text()
    assert "## What reproduces" in text and "Capture at the actuator mass" in text and "Capture at the tip" in text
    assert "reproduce" in text and "Mesh history of the best run" in text
    for fig in ("distance_best.png", "tensions_best.png", "distance_note_n50.png"):
        assert (tmp_path / "rep" / "figures" / fig).stat().st_size > 0
    # the statements are computed: every verdict is one of the three forms
    verdicts = [line for line in text.splitlines() if line.startswith("- ")]
    assert verdicts and all(("reproduce" in v) or ("n/a" in v) for v in verdicts)
