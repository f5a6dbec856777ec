"""The reproduction report: ``report.md`` and figures from the saved results of a reproduction.

Every number in the report is read from the results that :mod:`tetheropt.studies.reproduce`
saved; the only typed numbers are the note's own statements, quoted as such. Whether a
statement reproduces is decided by the code from our propagated (verified) histories.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Optional

import numpy as np

from ..io.results import RendezvousResult, write_atomic_text
from ..studies.reproduce import CaseOutcome, Reproduction
from .plots import plot_distance, plot_positions, plot_tensions

#: what the note states (quoted; the only typed numbers in the report)
NOTE = {
    "am_minutes_below_1m": 9.5,  # "proximity of less than 1 m for over 9.5 min"
    "tip_approach_m": 40.0,  # "approximately 40 m on three occasions in a 9-min interval"
    "tip_approaches": 3,
    "lower_over_upper": 1.5,  # "the lower tether segment needs to be about 1.5 times ... the upper"
    "tip_reel_rate_m_s": 200.0,  # "unrealistic reel rates of over 200 m/s"
    "am_reel_rate_m_s": (50.0, 60.0),  # "between 50 and 60 m/s ... when the payload is in close proximity"
}

def _local_minima(d: np.ndarray, below: float) -> list[float]:
    """Values of the local minima of ``d`` that lie below ``below``."""
    i = np.flatnonzero((d[1:-1] < d[:-2]) & (d[1:-1] <= d[2:]) & (d[1:-1] < below)) + 1
    return [float(d[k]) for k in i]


def _segment_stats(r: RendezvousResult) -> dict[str, float]:
    n = r.summary["n_segments"]
    lengths = [np.asarray(r.nodes[f"length{j}_km"]) for j in range(1, n + 1)]
    out = {f"mean_length{j}_km": float(np.mean(v)) for j, v in enumerate(lengths, 1)}
    if n >= 2:
        out["lower_over_upper_mean"] = float(np.mean(lengths[1]) / np.mean(lengths[0]))
        u1, u2 = np.asarray(r.dense["u1"]), np.asarray(r.dense["u2"])
        out["tension_difference_rel"] = float(np.max(np.abs(u1 - u2)) / max(np.max(np.abs(u1)), 1e-300))
    return out


def _prox(r: Optional[RendezvousResult], which: str) -> dict[str, Any]:
    if r is None:
        return {}
    return r.summary["metrics"].get(which, {}).get("proximity", {})


def _fmt(v: Any, f: str = "{:.3g}") -> str:
    if v is None:
        return "-"
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, (int, np.integer)):
        return str(int(v))
    if isinstance(v, float):
        return f.format(v)
    if isinstance(v, (list, tuple)):
        return "-".join(_fmt(x, f) for x in v)
    return str(v)


def _verdict(ok: Optional[bool]) -> str:
    return "n/a (no verified solution)" if ok is None else ("**reproduces**" if ok else "**does not reproduce**")


def statements(am: CaseOutcome, tip: CaseOutcome) -> list[str]:
    """Plain statements, decided from the best verified (propagated) results."""
    lines = []
    a, t = am.best, tip.best
    if a is not None:
        minutes = _prox(a, "propagated")["minutes_below_1m"]
        ok = minutes >= NOTE["am_minutes_below_1m"]
        lines.append(
            f"- AM capture, < 1 m for over {NOTE['am_minutes_below_1m']} min: ours {minutes:.2f} min "
            f"(propagated), {_verdict(ok)}."
        )
        seg = _segment_stats(a)
        ratio = seg.get("lower_over_upper_mean")
        ok = ratio is not None and abs(ratio - NOTE["lower_over_upper"]) <= 0.25 * NOTE["lower_over_upper"]
        lines.append(
            f"- AM capture, lower segment about {NOTE['lower_over_upper']} x the upper: ours {ratio:.2f} x "
            f"(window means), {_verdict(ok)} (within 25 %)."
        )
        rate = a.summary["metrics"]["collocated"]["reel_rate_max_below_40m_m_s"]
        top = max(v for v in rate if v is not None) if any(v is not None for v in rate) else None
        lo, hi = NOTE["am_reel_rate_m_s"]
        ok = None if top is None else bool(top <= 1.2 * hi)
        lines.append(
            f"- AM capture, reel rates {lo:g}-{hi:g} m/s near the payload: ours up to {_fmt(top)} m/s while "
            f"within 40 m, {_verdict(ok)} (within 20 % of {hi:g})."
        )
        diff = seg.get("tension_difference_rel")
        lines.append(
            f"- AM capture, tensions 'virtually identical': ours differ by up to {_fmt(diff)} of the largest "
            f"u1, {_verdict(None if diff is None else diff < 0.1)} (below 10 %)."
        )
    if t is not None:
        d = np.asarray(t.dense["distance_prop_m"])
        minima = _local_minima(d, 2.0 * NOTE["tip_approach_m"])
        ok = len(minima) == NOTE["tip_approaches"] and all(m <= 2.0 * NOTE["tip_approach_m"] for m in minima)
        lines.append(
            f"- Tip capture, ~{NOTE['tip_approach_m']:g} m on {NOTE['tip_approaches']} occasions: ours "
            f"{len(minima)} close approaches below {2 * NOTE['tip_approach_m']:g} m with minima "
            f"{', '.join(f'{m:.1f}' for m in minima) or '-'} m (propagated), {_verdict(ok)}."
        )
        rate = t.summary["metrics"]["collocated"]["reel_rate_max_m_s"]
        top = max(rate)
        lines.append(
            f"- Tip capture, reel rates over {NOTE['tip_reel_rate_m_s']:g} m/s: ours up to {top:.0f} m/s, "
            f"{_verdict(top > NOTE['tip_reel_rate_m_s'])}."
        )
        frac = t.summary["metrics"]["collocated"]["tension"]["fraction_at_bounds"]
        lines.append(
            f"- Tip capture, lower-segment tension at its lower limit for nearly the whole window: ours at a "
            f"bound {100 * frac[-1]:.0f} % of the time, {_verdict(frac[-1] > 0.5)} (more than half)."
        )
    if a is not None and t is not None:
        ratio = t.summary["cost_km2_rad"] / a.summary["cost_km2_rad"]
        dmin = _prox(t, "propagated")["min_distance_m"] / max(_prox(a, "propagated")["min_distance_m"], 1e-300)
        lines.append(
            f"- AM capture 'two orders of magnitude more effective' than tip capture: cost ratio tip/AM "
            f"{ratio:.3g}, closest-approach ratio {dmin:.3g}, {_verdict(ratio >= 100 or dmin >= 100)} "
            "(either ratio >= 100)."
        )
    return lines


def _case_table(c: CaseOutcome) -> list[str]:
    rows = [("note's discretisation (1 x LGL 50)", c.note_n50), ("best verified multi-start, refined", c.best)]
    out = [
        "| run | IPOPT | iterations | solve s | cost (km^2 rad) | verified: max diff (m) | clipped diff (m) "
        "| min dist. coll./prop. (m) | < 1 m coll./prop. (min) | < 10 m coll./prop. (min) "
        "| < 40 m coll./prop. (min) | approaches < 40 m prop. |",
        "|" + "---|" * 12,
    ]
    for label, r in rows:
        if r is None:
            out.append(f"| {label} | no verified run | | | | | | | | | | |")
            continue
        v, sv = r.summary["verification"], r.solver
        pc, pp = _prox(r, "collocated"), _prox(r, "propagated")

        def pair(key: str, f: str = "{:.2f}") -> str:
            return f"{_fmt(pc.get(key), f)} / {_fmt(pp.get(key), f)}"

        out.append(
            f"| {label} | {sv['status']} | {sv['iterations']} | {sv['solve_time_s']:.2f} | "
            f"{r.summary['cost_km2_rad']:.4g} | {_fmt(v['verified'])}: {v['max_distance_diff_m']:.3g} | "
            f"{_fmt(v.get('max_distance_diff_clipped_m'))} | {pair('min_distance_m', '{:.3g}')} | "
            f"{pair('minutes_below_1m')} | {pair('minutes_below_10m')} | {pair('minutes_below_40m')} | "
            f"{_fmt(pp.get('approaches_below_40m'))} |"
        )
    return out


def _history_table(r: RendezvousResult) -> list[str]:
    keys = ["iteration", "intervals", "nodes", "degrees", "status", "nlp_iterations", "cost", "max_defect"]
    keys += ["max_local_propagation_error", "max_control_violation", "propagated_mismatch", "solve_time_s"]
    rows = [h for h in r.history if "iteration" in h]
    if not rows:
        return ["(no refinement history)"]
    out = ["| " + " | ".join(keys) + " |", "|" + "---|" * len(keys)]
    for h in rows:
        out.append("| " + " | ".join(_fmt(h.get(k)) for k in keys) + " |")
    return out


def write_report(rep: Reproduction) -> Path:
    """Figures (from the saved results) and ``report.md`` in ``rep.out``; returns the report's path."""
    out, am, tip, total_s, starts, seed = rep.out, rep.am, rep.tip, rep.total_s, rep.starts, rep.seed
    figs = out / "figures"
    figs.mkdir(exist_ok=True)
    best = [c.best for c in (am, tip) if c.best is not None]
    images = []
    if best:
        images.append(plot_distance(best, figs / "distance_best.png"))
        images.append(plot_tensions(best, figs / "tensions_best.png"))
        images += [plot_positions(r, figs / f"positions_best_{c}.png") for c, r in zip(("am", "tip"), best)]
    images.append(plot_distance([am.note_n50, tip.note_n50], figs / "distance_note_n50.png"))
    lines = [
        "# Reproduction of the note's prolonged-rendezvous results",
        "",
        "Generated by `tetheropt reproduce`; every number below was read from the saved results in this folder.",
        f"Multi-start: {starts} starts per case, seed {seed}, hp refinement enabled; total wall time {total_s:.0f} s.",
        "",
        "## What reproduces",
        "",
        *statements(am, tip),
        "",
    ]
    for c in (am, tip):
        lines += [f"## Capture at the {'actuator mass' if c.capture == 'am' else 'tip'}", ""]
        lines += _case_table(c) + [""]
        sp = c.spread
        lines.append(
            f"Multi-start spread: {sp['verified']} of {sp['runs']} runs verified; cost (km^2 rad) min "
            f"{_fmt(sp['cost_km2_rad_min'])}, median {_fmt(sp['cost_km2_rad_median'])}, max "
            f"{_fmt(sp['cost_km2_rad_max'])}; time below 1 m {_fmt(sp['minutes_below_1m_range'], '{:.2f}')} min. "
            f"Case wall time {c.wall_time_s:.0f} s."
        )
        lines += ["", "| start | status | initial mesh | cost (km^2 rad) | < 1 m prop. (min) | wall s |", "|---|---|---|---|---|---|"]
        for r in sorted(c.rows, key=lambda r: r["start"]):
            lines.append(
                f"| {r['start']} | {r['status']} | {r['mesh.intervals']} x {r['mesh.degree']} | "
                f"{_fmt(r['cost_km2_rad'], '{:.4g}')} | {_fmt(r['minutes_below_1m'], '{:.2f}')} | "
                f"{_fmt(r['wall_time_s'], '{:.1f}')} |"
            )
        if c.best is not None:
            ref = c.best.summary.get("refinement", {})
            lines += ["", f"Mesh history of the best run ({_fmt(ref.get('reason'))}):", ""]
            lines += _history_table(c.best)
            cs = c.best.summary.get("costates", {})
            lines += [
                "",
                f"Costate check (Hamiltonian, dH/dnu = explicit partial): largest mismatch "
                f"{_fmt(cs.get('max_rel'))} relative, {_fmt(cs.get('interior_max_rel'))} at interior nodes.",
            ]
        lines.append("")
    lines += ["## Figures", ""] + [f"![{p.stem}](figures/{p.name})" for p in images] + [""]
    path = out / "report.md"
    write_atomic_text(path, "\n".join(lines))
    return path
