"""Results as data: a result object that is saved atomically as JSON + CSV and loaded back.

Layout of a result folder::

    result.json    scenario, solver status, mesh, verification, metrics (physical units)
    nodes.csv      states at the state support points (nondimensional and physical columns)
    controls.csv   tensions at the control points (nondimensional and N) and costate estimates
    dense.csv      the collocated and the propagated histories on a uniform grid

Every figure and report is drawn from these files (:func:`load_result`), never from solver
internals. A folder is written next to its destination and renamed into place, so an
interrupted save leaves either the old folder or the new one, never a mixture; an existing
folder is only replaced with ``force=True``.
"""

from __future__ import annotations

import csv
import json
import os
import shutil
import tempfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

TABLES = ("nodes", "controls", "dense")
FORMAT_VERSION = 1


class OutputExistsError(FileExistsError):
    """The output folder exists and ``force`` was not given."""


@dataclass
class RendezvousResult:
    """One solved (or failed) scenario; tables are dicts of equal-length 1-D columns."""

    scenario: dict[str, Any]
    solver: dict[str, Any]
    mesh: dict[str, Any]
    summary: dict[str, Any]
    nodes: dict[str, np.ndarray] = field(default_factory=dict)
    controls: dict[str, np.ndarray] = field(default_factory=dict)
    dense: dict[str, np.ndarray] = field(default_factory=dict)
    history: list[dict[str, Any]] = field(default_factory=list)

    @property
    def converged(self) -> bool:
        return bool(self.solver.get("success"))

    @property
    def verified(self) -> bool:
        return bool(self.summary.get("verification", {}).get("verified"))

    def table(self, name: str) -> dict[str, np.ndarray]:
        if name not in TABLES:
            raise KeyError(f"unknown table {name!r}; expected one of {TABLES}")
        return getattr(self, name)

    def meta(self) -> dict[str, Any]:
        return {
            "format_version": FORMAT_VERSION,
            "scenario": self.scenario,
            "solver": self.solver,
            "mesh": self.mesh,
            "summary": self.summary,
            "history": self.history,
        }


def _jsonable(obj: Any) -> Any:
    if isinstance(obj, dict):
        return {str(k): _jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return _jsonable(obj.tolist())
    if isinstance(obj, (np.integer,)):
        return int(obj)
    if isinstance(obj, (np.floating, float)):
        v = float(obj)
        return v if np.isfinite(v) else None
    if isinstance(obj, np.bool_):
        return bool(obj)
    return obj


def named_columns(names: list[str], values: np.ndarray) -> dict[str, np.ndarray]:
    """Table columns ``{names[i]: values[i]}`` from the rows of a 2-D array."""
    return {name: values[i] for i, name in enumerate(names)}


def _write_table(path: Path, columns: dict[str, np.ndarray]) -> None:
    names = list(columns)
    data = np.column_stack([np.asarray(columns[k], dtype=float) for k in names]) if names else np.empty((0, 0))
    with path.open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(names)
        for row in data:
            w.writerow([repr(float(v)) for v in row])


def read_table(path: Path) -> dict[str, np.ndarray]:
    """Columns of a CSV table written by this module (header row, then numbers)."""
    with path.open(newline="") as fh:
        rows = list(csv.reader(fh))
    if not rows or not rows[0]:
        return {}
    names, body = rows[0], np.array(rows[1:], dtype=float).reshape(-1, len(rows[0]))
    return {k: body[:, i] for i, k in enumerate(names)}


def write_atomic_text(path: Path, text: str) -> None:
    """Write ``text`` to ``path`` via a temporary file in the same folder and a rename."""
    path = Path(path)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "w") as fh:
            fh.write(text)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def prepare_output(out: str | Path, force: bool = False) -> Path:
    """Check ``out`` can be (re)written; raises :class:`OutputExistsError` unless ``force``."""
    out = Path(out)
    if out.exists() and not force:
        raise OutputExistsError(f"output folder {out} exists; use --force to replace it")
    if out.exists() and not out.is_dir():
        raise OutputExistsError(f"output path {out} exists and is not a folder")
    out.parent.mkdir(parents=True, exist_ok=True)
    return out


def commit_folder(staging: Path, out: Path) -> None:
    """Move a fully written ``staging`` folder to ``out``, replacing an old one last."""
    backup = None
    if out.exists():
        backup = out.with_name(f".{out.name}.old-{os.getpid()}")
        os.replace(out, backup)
    os.replace(staging, out)
    if backup is not None:
        shutil.rmtree(backup, ignore_errors=True)


def save_result(result: RendezvousResult, out: str | Path, force: bool = False) -> Path:
    """Write ``result`` to folder ``out`` atomically (see module docstring)."""
    out = prepare_output(out, force)
    staging = Path(tempfile.mkdtemp(dir=out.parent, prefix=f".{out.name}.staging-"))
    try:
        (staging / "result.json").write_text(json.dumps(_jsonable(result.meta()), indent=2, allow_nan=False))
        for name in TABLES:
            _write_table(staging / f"{name}.csv", result.table(name))
        commit_folder(staging, out)
    except BaseException:
        shutil.rmtree(staging, ignore_errors=True)
        raise
    return out


def load_result(folder: str | Path) -> RendezvousResult:
    """Load a folder written by :func:`save_result`."""
    folder = Path(folder)
    meta_path = folder / "result.json"
    if not meta_path.is_file():
        raise FileNotFoundError(f"{folder} is not a result folder (no result.json)")
    meta = json.loads(meta_path.read_text())
    if meta.get("format_version") != FORMAT_VERSION:
        raise ValueError(f"{meta_path}: unsupported format_version {meta.get('format_version')!r}")
    tables = {name: read_table(folder / f"{name}.csv") for name in TABLES}
    return RendezvousResult(
        scenario=meta["scenario"],
        solver=meta["solver"],
        mesh=meta["mesh"],
        summary=meta["summary"],
        history=meta.get("history", []),
        **tables,
    )
