"""Closed-loop data: one run of a controller in the truth simulator, and the folders it lives in.

A closed-loop folder (a run, or a plan) is written like a result folder
(:mod:`tetheropt.io.results`): ``result.json`` (``"kind"``, format version, metadata in
physical units) and one CSV table per entry of ``tables``, staged next to the destination and
renamed into place, so an interrupted save leaves the old folder or the new one, never a
mixture; an existing folder is only replaced with ``force=True``.

:class:`ClosedLoopResult` tables:

* ``samples``: one row per control sample ``k`` (the sample ``[t_k, t_k + dt]``): time, the
  commanded and applied tensions (N), what the controller saw (measured distance, estimated
  payload offset), the truth at the sample's start (distance, lengths, spool tensions), the
  truth's extremes over the sample (tension, reel rate, slack events) and the controller's
  diagnostics (for the receding-horizon controller: re-solve wall time, iterations, success,
  fallback, overrun);
* ``dense``: the truth every ``dt / outputs_per_sample``: the true capture-point to payload
  distance (m), every mass and the payload in the mother's Hill frame (m), spool tensions (N),
  reel rates (m/s) and paid-out lengths (m).
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .errors import InputError
from .outputs import RESULT_FORMAT
from .results import jsonable, read_result_json, read_table, result_folder, write_table

FORMAT_VERSION = 1
RUN_KIND = "closedloop"


def write_folder(folder: str | Path, kind: str, meta: dict[str, Any], tables: dict[str, dict[str, np.ndarray]]) -> Path:
    """Write ``result.json`` (``meta`` with ``kind`` and the table names) and one CSV per table
    into ``folder`` (created: a staging folder of :func:`tetheropt.io.results.result_folder`,
    which records its files when it is committed, or a sub-folder of one: e.g. :func:`tetheropt.control.plan.write_plan`)."""
    folder = Path(folder)
    folder.mkdir(exist_ok=True)
    head = {"format": RESULT_FORMAT, "kind": kind, "format_version": FORMAT_VERSION, "tables": list(tables), **meta}
    (folder / "result.json").write_text(json.dumps(jsonable(head), indent=2, allow_nan=False))
    for name, columns in tables.items():
        write_table(folder / f"{name}.csv", columns)
    return folder


def save_folder(out: str | Path, kind: str, meta: dict[str, Any], tables: dict[str, dict[str, np.ndarray]],
                force: bool = False) -> Path:
    """:func:`write_folder` into the folder ``out``, atomically (see the module docstring)."""
    with result_folder(out, force) as staging:
        write_folder(staging, kind, meta, tables)
    return Path(out)


def load_folder(folder: str | Path, kind: str) -> tuple[dict[str, Any], dict[str, dict[str, np.ndarray]]]:
    """``(meta, tables)`` of a folder written by :func:`save_folder` with this ``kind``."""
    folder = Path(folder)
    path = folder / "result.json"
    meta = read_result_json(folder, kind)
    if not isinstance(meta, dict) or meta.get("kind") != kind or meta.get("format_version") != FORMAT_VERSION:
        got = meta if isinstance(meta, dict) else {}
        raise InputError(f"{path}: not a {kind} folder (kind {got.get('kind')!r}, format_version {got.get('format_version')!r})")
    return meta, {name: read_table(folder / f"{name}.csv") for name in meta["tables"]}


@dataclass
class ClosedLoopResult:
    """One closed-loop run (see the module docstring for the tables).

    ``meta`` holds the scenario (with its closed-loop tables), the controller, the run index
    and seeds, the uncertainty realisation, the plan's summary, ``status`` (``"ok"``, or
    ``"sim_error"`` / ``"controller_error"`` with ``error``: the run stopped early), the
    metrics (:func:`tetheropt.workflows.closedloop.run_metrics`), the truth's integrator
    statistics, per-sample statuses of the re-solves (``resolve_status``), the events (failed
    or late re-solves and what was applied instead) and the wall time.
    """

    meta: dict[str, Any]
    samples: dict[str, np.ndarray] = field(default_factory=dict)
    dense: dict[str, np.ndarray] = field(default_factory=dict)

    @property
    def controller(self) -> str:
        return str(self.meta["controller"])

    @property
    def metrics(self) -> dict[str, Any]:
        return self.meta["metrics"]

    @property
    def ok(self) -> bool:
        return self.meta.get("status") == "ok"


def write_run(result: ClosedLoopResult, folder: str | Path) -> Path:
    """Write a run into ``folder`` (see :func:`write_folder`)."""
    return write_folder(folder, RUN_KIND, result.meta, {"samples": result.samples, "dense": result.dense})


def save_run(result: ClosedLoopResult, out: str | Path, force: bool = False) -> Path:
    """Write a run to the folder ``out`` atomically."""
    with result_folder(out, force) as staging:
        write_run(result, staging)
    return Path(out)


def load_run(folder: str | Path) -> ClosedLoopResult:
    """Load a folder written by :func:`save_run`."""
    meta, tables = load_folder(folder, RUN_KIND)
    for key in ("format", "kind", "format_version", "tables", "files"):
        meta.pop(key, None)
    return ClosedLoopResult(meta, tables.get("samples", {}), tables.get("dense", {}))


__all__ = ["ClosedLoopResult", "load_folder", "load_run", "save_folder", "save_run", "write_folder", "write_run"]
