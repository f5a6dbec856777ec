"""Trade curves drawn from a sweep's summary table (Parquet or SQLite), as PNG.

* :func:`plot_trade_curves`  rows: time within 1 m and 10 m (propagated), total tether length,
  peak reel rate while within 40 m, cost; columns: one per numeric axis of the sweep (x), one
  line per combination of the other axes. Filled markers: verified cases; open markers: solved
  but not verified; failed cases are left out (their count is in the title).
* :func:`plot_trade_map`     for exactly two numeric axes: the time within 1 m and 10 m as
  annotated maps over the grid (NV = not verified, - = failed).
* :func:`plot_length_vs_proximity` total tether length against the time within 10 m.

Non-numeric axes (``tether.actuator_mass``, ``tether.capture``...) group the lines, so an
AM vs no-AM sweep draws one curve per case of that flag.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from .plots import save_figure  # noqa: E402

#: short axis labels for the figures
LABELS = {
    "window.length_rad": "window length (rad)",
    "tether.mass_ratio": "mass ratio Pi = m1/m2",
    "tether.actuator_mass": "AM",
    "tether.total_length_max_km": "total length cap (km)",
    "tether.reel_rate_max_m_s": "reel-rate bound (m/s)",
    "orbit.payload_radius_km": "R_p (km)",
    "mesh.degree": "N",
}

#: (column, label, log scale) of the rows of the trade-curve figure
TRADE_METRICS = [
    ("minutes_below_1m", "time within 1 m (min)", False),
    ("minutes_below_10m", "time within 10 m (min)", False),
    ("total_length_max_km", "max total tether length (km)", False),
    ("reel_rate_max_below_40m_m_s", "max reel rate within 40 m (m/s)", False),
    ("cost_km2_rad", "cost J (km^2 rad)", True),
]


def _label(key: str) -> str:
    return LABELS.get(key, key)


def _is_number(v: Any) -> bool:
    return isinstance(v, (int, float, np.integer, np.floating)) and not isinstance(v, (bool, np.bool_))


def numeric_axes(df, axes: list[str]) -> list[str]:
    """Axes whose values are all numbers (the candidates for an x axis)."""
    out = []
    for a in axes:
        vals = [v for v in df[a] if v is not None and not (isinstance(v, float) and math.isnan(v))]
        if vals and all(_is_number(v) for v in vals) and len(set(vals)) > 1:
            out.append(a)
    return out


def _groups(df, keys: list[str]):
    """``(label, sub-frame)`` per combination of ``keys`` (in order of appearance)."""
    if not keys:
        yield "", df
        return
    combos = list(dict.fromkeys(tuple(r) for r in df[keys].itertuples(index=False, name=None)))
    for combo in combos:
        mask = np.ones(len(df), dtype=bool)
        for k, v in zip(keys, combo):
            mask &= (df[k] == v).to_numpy() if v is not None else df[k].isna().to_numpy()
        yield ", ".join(f"{_label(k)} = {v:g}" if _is_number(v) else f"{_label(k)} = {v}" for k, v in zip(keys, combo)), df[mask]


def _failed_note(df) -> str:
    nv = int((df["status"] == "unverified").sum())
    bad = int(df["status"].isin(["solver_failed", "error"]).sum())
    parts = [f"{len(df)} cases"] + ([f"{nv} not verified"] if nv else []) + ([f"{bad} failed"] if bad else [])
    return ", ".join(parts)


def plot_trade_curves(df, meta: dict, path: str | Path, metrics=TRADE_METRICS) -> Path:
    """Trade curves: one column per numeric axis, one row per metric (see module docstring)."""
    axes = list(meta.get("axes") or [])
    xs = numeric_axes(df, axes) or ["case_index"]
    metrics = [m for m in metrics if m[0] in df]
    fig, grid = plt.subplots(len(metrics), len(xs), figsize=(4.6 * len(xs), 2.5 * len(metrics)), squeeze=False)
    solved = df[df["status"].isin(["verified", "unverified"])]
    for j, x in enumerate(xs):
        others = [a for a in axes if a != x]
        for i, (col, ylabel, log) in enumerate(metrics):
            ax = grid[i, j]
            for g, (lab, sub) in enumerate(_groups(solved, others)):
                sub = sub.sort_values(x)
                ok = sub["status"] == "verified"
                color = f"C{g % 10}"
                ax.plot(sub[x][ok], sub[col][ok], "o-", color=color, ms=4, lw=1.2, label=lab or None)
                if (~ok).any():
                    ax.plot(sub[x][~ok], sub[col][~ok], "o", mfc="none", color=color, ms=6)
            if log:
                ax.set_yscale("log")
            ax.grid(True, alpha=0.3)
            if j == 0:
                ax.set_ylabel(ylabel, fontsize=8)
            if i == len(metrics) - 1:
                ax.set_xlabel(_label(x))
        handles, labels = grid[0, j].get_legend_handles_labels()
        if labels:
            grid[0, j].legend(fontsize=6, ncol=2 if len(labels) > 4 else 1)
    fig.suptitle(f"Trade curves: {meta.get('name', 'sweep')} ({_failed_note(df)}; open markers = not verified)", fontsize=10)
    fig.tight_layout()
    return save_figure(fig, path)


def plot_trade_map(df, meta: dict, path: str | Path, metrics=("minutes_below_1m", "minutes_below_10m")) -> Path:
    """Annotated maps of ``metrics`` over a two-axis grid."""
    xs = numeric_axes(df, list(meta.get("axes") or []))
    if len(xs) != 2:
        raise ValueError(f"a trade map needs exactly two numeric axes, the sweep has {xs}")
    ax_y, ax_x = xs
    xv, yv = sorted(set(df[ax_x])), sorted(set(df[ax_y]))
    fig, panels = plt.subplots(1, len(metrics), figsize=(5.2 * len(metrics), 4.2), squeeze=False)
    for p, col in enumerate(metrics):
        ax = panels[0, p]
        z = np.full((len(yv), len(xv)), np.nan)
        text = {}
        for _, r in df.iterrows():
            iy, ix = yv.index(r[ax_y]), xv.index(r[ax_x])
            if r["status"] == "verified":
                z[iy, ix] = r[col]
                text[iy, ix] = f"{r[col]:.2f}"
            else:
                text[iy, ix] = "NV" if r["status"] == "unverified" else "-"
        im = ax.imshow(z, origin="lower", cmap="viridis", aspect="auto")
        for (iy, ix), t in text.items():
            ax.text(ix, iy, t, ha="center", va="center", fontsize=7, color="w" if t in ("NV", "-") else "k",
                    bbox=dict(boxstyle="round,pad=0.15", fc="0.3" if t in ("NV", "-") else "w", alpha=0.6, lw=0))
        ax.set_xticks(range(len(xv)), [f"{v:g}" for v in xv])
        ax.set_yticks(range(len(yv)), [f"{v:g}" for v in yv])
        ax.set_xlabel(_label(ax_x))
        ax.set_ylabel(_label(ax_y))
        label = dict((m[0], m[1]) for m in TRADE_METRICS).get(col, col)
        ax.set_title(label + " (verified cases)", fontsize=9)
        fig.colorbar(im, ax=ax, shrink=0.85)
    fig.suptitle(f"{meta.get('name', 'sweep')}: {_failed_note(df)}", fontsize=10)
    fig.tight_layout()
    return save_figure(fig, path)


def plot_length_vs_proximity(df, meta: dict, path: str | Path) -> Path:
    """Total tether length (km) against the time within 10 m (min), coloured by the first axis."""
    axes = list(meta.get("axes") or [])
    solved = df[df["status"] == "verified"]
    fig, ax = plt.subplots(figsize=(6.4, 4.4))
    key = [axes[0]] if axes else []
    for g, (lab, sub) in enumerate(_groups(solved, key)):
        ax.plot(sub["minutes_below_10m"], sub["total_length_max_km"], "o", color=f"C{g % 10}", label=lab or None)
    ax.set_xlabel("time within 10 m (min, propagated)")
    ax.set_ylabel("max total tether length (km)")
    ax.grid(True, alpha=0.3)
    if key:
        ax.legend(fontsize=7)
    ax.set_title(f"Tether length vs proximity: {meta.get('name', 'sweep')} (verified cases)", fontsize=10)
    return save_figure(fig, path)


def plot_summary(df, meta: dict, out: str | Path, force: bool = False) -> list[Path]:
    """Every trade figure that fits the sweep's axes into folder ``out``."""
    from ..io.outputs import OutputExistsError

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    jobs = [("trade_curves.png", plot_trade_curves), ("length_vs_proximity.png", plot_length_vs_proximity)]
    if len(numeric_axes(df, list(meta.get("axes") or []))) == 2:
        jobs.append(("trade_map.png", plot_trade_map))
    for name, _ in jobs:
        if (out / name).exists() and not force:
            raise OutputExistsError(f"{out / name} exists; use --force to replace it")
    return [fn(df, meta, out / name) for name, fn in jobs]


__all__ = ["plot_trade_curves", "plot_trade_map", "plot_length_vs_proximity", "plot_summary", "numeric_axes"]
