"""The flyable plan the closed loop starts from and the controllers track or re-plan.

A :class:`Plan` is data: tensions held constant over a grid of ``K`` plan intervals (what a
sampled winch applies, inside the tension bounds at every instant), the control-model states
that these tensions produce, sampled at every *control sample* (a plan interval is a whole
number of samples), and a dense distance history. It is made by
:func:`tetheropt.workflows.closedloop.make_plan` (re-solve of the rendezvous OCP with
zero-order-hold tensions, verified by DOP853) and saved and loaded as a folder
(:func:`save_plan`, :func:`load_plan`).

Conventions: nondimensional arrays as in :mod:`tetheropt.tether.model` (time ``nu`` in rad of
the mother's orbit, lengths in ``L``, tensions ``u = T / (m_1 omega^2 L)``); ``tension_unit_N``
converts to newtons; physical columns (s, min, m, N) in the dense table and the info.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..io.closedloop import load_folder, save_folder, write_folder
from ..io.results import seal_result_folder

PLAN_KIND = "plan"


@dataclass
class Plan:
    """A zero-order-hold tension plan and its control-model trajectory.

    ``nu_grid`` (K + 1) plan-grid times; ``u`` (n, K) the tensions held on each plan interval;
    ``nu`` (N + 1) the control-sample times (``N = K r`` samples of ``sample_interval_s``);
    ``x`` (4 n, N + 1) the control-model states at the samples (DOP853 propagation of the held
    commands through the winch lag from ``x[:, 0]``); ``tension`` (n, N + 1) the tensions at the
    samples (equal to the commands without a lag); ``lag_s`` the winch lag the plan assumes;
    ``dense`` ``{"t_s", "time_min", "distance_m"}`` on the closed
    loop's output grid; ``info``: how it was made, its cost, verification and metrics;
    ``solution``: the plan NLP's scaled primal and dual vectors (``w``, ``lam_x``, ``lam_g``),
    which warm-start the receding-horizon controller's first re-solve.
    """

    nu_grid: np.ndarray
    u: np.ndarray
    nu: np.ndarray
    x: np.ndarray
    tension_unit_N: float
    sample_interval_s: float
    interval_s: float
    tension: np.ndarray = field(default_factory=lambda: np.zeros((0, 0)))
    lag_s: float = 0.0
    info: dict[str, Any] = field(default_factory=dict)
    dense: dict[str, np.ndarray] = field(default_factory=dict)
    solution: dict[str, np.ndarray] = field(default_factory=dict)

    @property
    def n(self) -> int:
        return int(self.u.shape[0])

    @property
    def samples(self) -> int:
        """Control samples ``N``."""
        return int(self.nu.size - 1)

    @property
    def samples_per_interval(self) -> int:
        return int(round(self.interval_s / self.sample_interval_s))

    @property
    def x0(self) -> np.ndarray:
        return self.x[:, 0].copy()

    @property
    def y(self) -> np.ndarray:
        """``(5 n, N + 1)``: chain states and tensions at the samples (the controllers' state)."""
        return np.vstack([self.x, self.tension])

    def sample_tensions(self) -> np.ndarray:
        """``(n, N)``: the plan's tension in every control sample (nondimensional)."""
        return np.repeat(self.u, self.samples_per_interval, axis=1)[:, : self.samples]

    def tension_at(self, nu: float) -> np.ndarray:
        """The held tension (nondimensional, ``n``) at time ``nu`` (the interval containing it;
        the last one at and beyond the end)."""
        i = int(np.clip(np.searchsorted(self.nu_grid, nu, side="right") - 1, 0, self.u.shape[1] - 1))
        return self.u[:, i].copy()


def plan_tables(plan: Plan) -> tuple[dict[str, Any], dict[str, dict[str, np.ndarray]]]:
    """``(meta, tables)`` of a plan folder."""
    n = plan.n
    meta = {
        "tension_unit_N": plan.tension_unit_N,
        "sample_interval_s": plan.sample_interval_s,
        "interval_s": plan.interval_s,
        "lag_s": plan.lag_s,
        "info": plan.info,
    }
    grid = {"nu": plan.nu_grid[:-1], **{f"u{j + 1}": plan.u[j] for j in range(n)}}
    grid["nu_end"] = plan.nu_grid[1:]
    samples = {"nu": plan.nu, **{f"x{i}": plan.x[i] for i in range(plan.x.shape[0])},
               **{f"T{j + 1}": plan.tension[j] for j in range(n)}}
    tables = {"grid": grid, "samples": samples, "dense": plan.dense}
    tables.update({f"nlp_{k}": {k: v} for k, v in plan.solution.items()})
    return meta, tables


def write_plan(plan: Plan, folder: str | Path) -> Path:
    """Write ``plan`` into the new sub-folder ``folder`` of a staging folder (e.g. a run's, see
    ``tetheropt track``), sealed: a complete result folder of its own, which the parent's
    record lists and ``--force`` may replace with it."""
    folder = write_folder(folder, PLAN_KIND, *plan_tables(plan))
    seal_result_folder(folder)
    return folder


def save_plan(plan: Plan, out: str | Path, force: bool = False) -> Path:
    """Write ``plan`` to the folder ``out`` atomically (``result.json`` + CSV tables)."""
    return save_folder(out, PLAN_KIND, *plan_tables(plan), force)


def load_plan(folder: str | Path) -> Plan:
    """Load a folder written by :func:`save_plan`."""
    meta, tables = load_folder(folder, PLAN_KIND)
    grid, samples = tables["grid"], tables["samples"]
    n = sum(1 for k in grid if k.startswith("u"))
    nx = sum(1 for k in samples if k.startswith("x"))
    return Plan(
        nu_grid=np.append(grid["nu"], grid["nu_end"][-1]),
        u=np.vstack([grid[f"u{j + 1}"] for j in range(n)]),
        nu=samples["nu"],
        x=np.vstack([samples[f"x{i}"] for i in range(nx)]),
        tension_unit_N=float(meta["tension_unit_N"]),
        sample_interval_s=float(meta["sample_interval_s"]),
        interval_s=float(meta["interval_s"]),
        tension=np.vstack([samples[f"T{j + 1}"] for j in range(n)]),
        lag_s=float(meta["lag_s"]),
        info=meta["info"],
        dense=tables["dense"],
        solution={k[4:]: tables[k][k[4:]] for k in tables if k.startswith("nlp_")},
    )


__all__ = ["Plan", "load_plan", "plan_tables", "save_plan", "write_plan"]
