"""Figures drawn from saved results (:class:`RendezvousResult`), equivalent to the note's Figs. 3-6.

* :func:`plot_distance`  proximity of payload and capture point, log axis (Fig. 3), several results
* :func:`plot_tensions`  nondimensional tensions per segment (Fig. 4a, 4b), several results
* :func:`plot_positions` tether shapes and mass paths in orbital coordinates (Figs. 5, 6)
* :func:`plot_lengths`   segment lengths (km) and reel rates (m/s)

Orbital coordinates in the figures are the Hill frame in km: radial ``x`` up, along-track ``y``.
Every function writes one PNG and returns its path.
"""

from __future__ import annotations

from pathlib import Path
from typing import Sequence

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from ..io.results import RendezvousResult  # noqa: E402
from ..tether.geometry import all_nodes_hill, evaluate  # noqa: E402


def label(result: RendezvousResult) -> str:
    """Legend label: scenario name and capture mass."""
    node = result.summary["capture_node"]
    n = result.summary["n_segments"]
    where = "tip" if node == n else ("AM" if node == 1 else f"mass {node}")
    return f"{result.scenario.get('name', 'scenario')}: capture at {where}"


def save_figure(fig: plt.Figure, path: str | Path) -> Path:
    """Write ``fig`` to ``path`` (PNG, 130 dpi) through a temporary file and a rename; close it."""
    path = Path(path)
    tmp = path.with_name(f".{path.name}.tmp.png")
    fig.savefig(tmp, dpi=130, bbox_inches="tight")
    plt.close(fig)
    tmp.replace(path)
    return path


def plot_distance(results: Sequence[RendezvousResult], path: str | Path) -> Path:
    """Distance (m, log axis) vs time (min): collocated solid, propagated dashed (Fig. 3)."""
    fig, ax = plt.subplots(figsize=(7.5, 4.2))
    for i, r in enumerate(results):
        d = r.dense
        color = f"C{i}"
        if "distance_coll_m" in d:
            ax.semilogy(d["time_min"], np.maximum(d["distance_coll_m"], 1e-3), color=color, label=f"{label(r)} (collocated)")
        if np.all(np.isfinite(d["distance_prop_m"])):
            ax.semilogy(
                d["time_min"],
                np.maximum(d["distance_prop_m"], 1e-3),
                "--" if "distance_coll_m" in d else "-",
                color=color,
                lw=1,
                label="propagated" if "distance_coll_m" in d else f"{label(r)} (propagated)",
            )
    for thr in (1.0, 40.0):
        ax.axhline(thr, color="0.6", lw=0.7, ls=":")
    ax.set_xlabel("time from nominal rendezvous (min)")
    ax.set_ylabel("payload to capture point distance (m)")
    ax.set_title("Proximity of the payload to the capture point")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    return save_figure(fig, path)


def plot_tensions(results: Sequence[RendezvousResult], path: str | Path) -> Path:
    """Nondimensional tension per segment vs time (Fig. 4), applied controls on the dense grid."""
    n = max(r.summary["n_segments"] for r in results)
    fig, axes = plt.subplots(n, 1, figsize=(7.5, 2.6 * n), sharex=True, squeeze=False)
    for i, r in enumerate(results):
        lo, hi = r.scenario["tether"]["tension_bounds"]
        for j in range(r.summary["n_segments"]):
            ax = axes[j, 0]
            ax.plot(r.dense["time_min"], r.dense[f"u{j + 1}"], color=f"C{i}", label=label(r))
            ax.plot(r.controls["time_min"], r.controls[f"u{j + 1}"], ".", color=f"C{i}", ms=3)
            ax.axhline(lo, color="0.5", lw=0.7, ls=":")
    for j in range(n):
        axes[j, 0].set_ylabel(f"u{j + 1} (nondim.)")
        axes[j, 0].set_yscale("symlog", linthresh=0.01)
        axes[j, 0].grid(True, alpha=0.3)
        axes[j, 0].set_title(f"({chr(97 + j)}) tension in segment {j + 1}", fontsize=9)
    axes[0, 0].legend(fontsize=8)
    axes[-1, 0].set_xlabel("time from nominal rendezvous (min)")
    return save_figure(fig, path)


def plot_positions(result: RendezvousResult, path: str | Path, snapshots: int = 9) -> Path:
    """Tether shapes at ``snapshots`` instants and the paths of every mass and the payload (km)."""
    sc = result.scenario
    n, node = result.summary["n_segments"], result.summary["capture_node"]
    L = sc["tether"]["reference_length_km"]
    suffix = "_coll" if "distance_coll_m" in result.dense else "_prop"
    names = [k[: -len(suffix)] for k in result.dense if k.endswith(suffix) and not k.startswith("distance")]
    x = np.vstack([result.dense[f"{s}{suffix}"] for s in names])
    nu = result.dense["nu"]
    rs = sc["orbit"]["mother_radius_km"] / L
    rp = sc["orbit"]["payload_radius_km"] / L
    masses = all_nodes_hill(n, x) * L
    payload = evaluate(n, node, rs, rp, nu, x)["payload"] * L
    fig, ax = plt.subplots(figsize=(7.5, 5.5))
    ax.plot(payload[1], payload[0], "k-", lw=1.5, label="payload")
    for j in range(n):
        ax.plot(masses[j, 1], masses[j, 0], lw=1, label=f"mass {j + 1}" + (" (capture)" if j + 1 == node else ""))
    for i in np.linspace(0, nu.size - 1, snapshots).astype(int):
        chain = np.vstack([[0.0, 0.0], masses[:, :, i]])
        ax.plot(chain[:, 1], chain[:, 0], "-o", color="0.4", lw=0.8, ms=3, alpha=0.7)
    ax.plot([0], [0], "ks", label="mother")
    ax.set_xlabel("along-track y (km)")
    ax.set_ylabel("radial x (km)")
    ax.set_aspect("equal")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8, loc="lower right")
    ax.set_title(f"Tether positions in orbital coordinates: {label(result)}", fontsize=10)
    return save_figure(fig, path)


def plot_lengths(result: RendezvousResult, path: str | Path) -> Path:
    """Segment lengths (km) and reel rates (m/s) from the node table."""
    n = result.summary["n_segments"]
    t = result.nodes["time_min"]
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(7.5, 5), sharex=True)
    for j in range(1, n + 1):
        a1.plot(t, result.nodes[f"length{j}_km"], ".-", ms=3, label=f"segment {j}")
        a2.plot(t, result.nodes[f"reel_rate{j}_m_s"], ".-", ms=3, label=f"segment {j}")
    a1.set_ylabel("length (km)")
    a2.set_ylabel("reel rate (m/s)")
    a2.set_xlabel("time from nominal rendezvous (min)")
    for a in (a1, a2):
        a.grid(True, alpha=0.3)
        a.legend(fontsize=8)
    a1.set_title(label(result), fontsize=10)
    return save_figure(fig, path)


def plot_result(result: RendezvousResult, folder: str | Path) -> list[Path]:
    """All single-result figures into ``folder``."""
    folder = Path(folder)
    return [
        plot_distance([result], folder / "distance.png"),
        plot_tensions([result], folder / "tensions.png"),
        plot_positions(result, folder / "positions.png"),
        plot_lengths(result, folder / "lengths.png"),
    ]


__all__ = ["plot_distance", "plot_tensions", "plot_positions", "plot_lengths", "plot_result"]
