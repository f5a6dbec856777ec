"""The README's Python API example runs verbatim (issue 11, item 15)."""

from __future__ import annotations

import re
from pathlib import Path

README = Path(__file__).resolve().parents[2] / "README.md"


def readme_api_example() -> str:
    text = README.read_text()
    section = text[text.index("### Python API\n"):]
    return re.search(r"```python\n(.*?)```", section, re.S).group(1)


def test_readme_python_api_example_runs_verbatim(tmp_path, monkeypatch, capsys):
    code = readme_api_example()
    for step in ("load_scenario", "solve(", "verification", "proximity", "dense[", "save_with_figures",
                 "load_result", "simulate_result", "plot_result"):
        assert step in code, step  # the tour covers every step the issue asks for
    monkeypatch.chdir(tmp_path)
    exec(compile(code, str(README) + ":python-api", "exec"), {"__name__": "readme"})
    out = capsys.readouterr().out
    assert "VERIFIED" in out and "closest" in out and "largest tension" in out
    for folder in ("results/am", "results/am-figures"):
        assert (tmp_path / folder / "distance.png").stat().st_size > 0
    # the example's folder is a complete result folder: --force may replace it later
    from tetheropt.io.outputs import result_folder_problem

    assert result_folder_problem(tmp_path / "results" / "am") is None
