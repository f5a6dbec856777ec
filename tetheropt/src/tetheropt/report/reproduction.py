"""The reproduction report: ``report.md`` and figures from the saved results of a reproduction.

Every number in the report is read from the results that :mod:`tetheropt.studies.reproduce`
saved; the only typed numbers are the note's own statements, quoted as such. Whether a
statement reproduces is decided by the code from our propagated (verified) histories.
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path
from typing import Any, Optional

import numpy as np

from ..io.results import RendezvousResult, write_atomic_text
from ..studies.reproduce import COARSE_PERIOD_S, CaseOutcome, Reading, Reproduction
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
            f"- AM capture, tensions 'virtually identical': ours differ by up to "
            f"{'-' if diff is None else f'{100 * diff:.0f} %'} of the largest "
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


def _tension_range(r: RendezvousResult, key: str) -> str:
    v = r.summary["verification"]
    lo, hi = v.get(f"{key}_min_N"), v.get(f"{key}_max_N")
    if lo is None:
        return "-"
    return f"{min(lo):.4g}..{max(hi):.4g}"


def _case_table(c: CaseOutcome) -> list[str]:
    rows = [
        ("note replica (1 x LGL 50, polynomial tensions)", c.replica),
        ("flyable default", c.default),
        ("best flyable, multi-start", c.best),
    ]
    out = [
        "| run | tensions | IPOPT | iterations | solve s | cost (km^2 rad) | verified: flown diff (m) "
        "| unclipped polynomial diff (m) | tension flown (N) | tension transcribed (N) | < 1 m prop. (min) "
        "| longest < 1 m (min) | min dist. prop. (m) | switching agreement (%) |",
        "|" + "---|" * 14,
    ]
    for label, r in rows:
        if r is None:
            out.append(f"| {label} | no verified run |" + " |" * 12)
            continue
        v, sv = r.summary["verification"], r.solver
        pp = _prox(r, "propagated")
        opt = r.summary.get("optimality") or {}
        agree = opt.get("switching_agreement")
        tensions = v.get("representation", "-")
        if v.get("command_period_s"):
            tensions += f", {v['command_period_s']:.3g} s"
        unclipped = "-" if v.get("bounded_by_construction") else _fmt(v.get("max_distance_diff_unclipped_m"))
        out.append(
            f"| {label} | {tensions} | {sv['status']} | {sv['iterations']} | {sv['solve_time_s']:.2f} | "
            f"{r.summary['cost_km2_rad']:.6g} | {_fmt(v['verified'])}: {v['max_distance_diff_m']:.3g} | {unclipped} | "
            f"{_tension_range(r, 'tension')} | {_tension_range(r, 'transcribed_tension')} | "
            f"{_fmt(pp.get('minutes_below_1m'), '{:.2f}')} | {_fmt(pp.get('longest_below_1m'), '{:.2f}')} | "
            f"{_fmt(pp.get('min_distance_m'), '{:.3g}')} | "
            f"{'-' if not agree else ', '.join(f'{100 * a:.1f}' for a in agree)} |"
        )
    return out


def _counted_rms_m(r: RendezvousResult) -> Optional[float]:
    """RMS of the flown distance (m) over the part of the window Eq. (17) counts."""
    window = r.scenario["window"].get("cost_rad") or [r.scenario["window"]["nu_start_rad"], r.scenario["window"]["nu_end_rad"]]
    nu, d = np.asarray(r.dense["nu"]), np.asarray(r.dense["distance_prop_m"])
    sel = (nu >= window[0]) & (nu <= window[1])
    return float(np.sqrt(np.mean(d[sel] ** 2))) if sel.any() else None


def _readings_table(readings: list[Reading]) -> list[str]:
    out = [
        "| reading | counted on nu (rad) | cost counted (km^2 rad) | verified: flown diff (m) | < 1 m (min) "
        "| longest unbroken < 1 m (min) | RMS distance, counted part (m) | the note's > 9.5 min |",
        "|" + "---|" * 8,
    ]
    for rd in readings:
        r = rd.result
        if r is None:
            out.append(f"| {rd.label} | | {rd.status} | | | | | |")
            continue
        v, pp = r.summary["verification"], _prox(r, "propagated")
        window = r.scenario["window"].get("cost_rad") or [r.scenario["window"]["nu_start_rad"], r.scenario["window"]["nu_end_rad"]]
        longest = pp.get("longest_below_1m")
        ok = None if not v["verified"] or longest is None else longest > NOTE["am_minutes_below_1m"]
        out.append(
            f"| {rd.label} | [{window[0]:g}, {window[1]:g}] | {r.summary['cost_km2_rad']:.4g} | "
            f"{_fmt(v['verified'])}: {v['max_distance_diff_m']:.2g} | {_fmt(pp.get('minutes_below_1m'), '{:.2f}')} | "
            f"{_fmt(longest, '{:.2f}')} | {_fmt(_counted_rms_m(r), '{:.3g}')} | {_verdict(ok)} |"
        )
    return out


def _start_table(c: CaseOutcome) -> list[str]:
    out = ["| start | guess | status | cost (km^2 rad) | < 1 m prop. (min) | iterations | wall s |", "|---|---|---|---|---|---|---|"]
    for r in sorted(c.rows, key=lambda r: r["start"]):
        out.append(
            f"| {r['start']} | {r.get('guess.kind') or 'scenario (fixed-length)'} | {r['status']} | "
            f"{_fmt(r['cost_km2_rad'], '{:.6g}')} | "
            f"{_fmt(r['minutes_below_1m'], '{:.2f}')} | {_fmt(r['iterations'])} | {_fmt(r['wall_time_s'], '{:.1f}')} |"
        )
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
        images += [plot_positions(r, figs / f"positions_best_{r.summary['capture_node']}.png") for r in best]
    for c in (am, tip):
        flown = [r for r in (c.best, c.replica) if r is not None]
        images.append(plot_tensions(flown, figs / f"tensions_{c.capture}_flyable_vs_replica.png"))
    images.append(plot_distance([am.replica, tip.replica], figs / "distance_note_replica.png"))
    # each reading's result, named after the reading for the legend (presentation only)
    done = [replace(rd.result, scenario={**rd.result.scenario, "name": rd.label.split(" (")[0]})
            for rd in rep.readings if rd.result is not None]
    if done:
        images.append(plot_distance(done, figs / "distance_readings_am.png"))
    lines = [
        "# Reproduction of the note's prolonged-rendezvous results",
        "",
        "Generated by `tetheropt reproduce`; every number below was read from the saved results in this folder.",
        f"Multi-start: {starts} starts per case, seed {seed}, each continued from {COARSE_PERIOD_S:g} s commands "
        f"onto the fine grid; total wall time {total_s:.0f} s. *Verified* means: the tensions as they would be "
        "commanded (bounded everywhere, at the command rate) reproduce the collocated distance history within "
        "`verify.tolerance_m` when flown in the independent propagation.",
        "",
        "## What reproduces",
        "",
        *statements(am, tip),
        "",
    ]
    if rep.readings:
        lines += [
            "## The headline (AM within 1 m for over 9.5 min) under each reading",
            "",
            "Eq. (19) starts the chain straight with zero length rates, so the AM cannot match the payload at the "
            "window's start; Eq. (17) over the whole window is dominated by that transient. Every reading flies "
            "the whole window; only the part Eq. (17) counts changes (`window.cost_rad`), or the initial length "
            "rates are freed.",
            "",
            *_readings_table(rep.readings),
            "",
        ]
    for c in (am, tip):
        lines += [f"## Capture at the {'actuator mass' if c.capture == 'am' else 'tip'}", ""]
        lines += _case_table(c) + [""]
        sp = c.spread
        lines.append(
            f"Multi-start spread (fine grid): {sp['verified']} of {sp['runs']} runs verified; cost (km^2 rad) min "
            f"{_fmt(sp['cost_km2_rad_min'], '{:.6g}')}, median {_fmt(sp['cost_km2_rad_median'], '{:.6g}')}, max "
            f"{_fmt(sp['cost_km2_rad_max'], '{:.6g}')}; {sp.get('within_0p5_percent_of_best', 0)} within 0.5 % of "
            f"the best; time below 1 m {_fmt(sp['minutes_below_1m_range'], '{:.2f}')} min. "
            f"Wall time of the runs on the fine grid, summed: "
            f"{sum(r['wall_time_s'] or 0.0 for r in c.rows):.0f} s."
        )
        lines += ["", *_start_table(c)]
        if c.best is not None:
            opt = c.best.summary.get("optimality") or {}
            if opt.get("available"):
                lines += [
                    "",
                    "Minimum principle along the flown best (adjoint integrated backwards along the propagation): "
                    f"switching functions agree with the bound pattern "
                    f"{', '.join(f'{100 * a:.1f}' for a in opt['switching_agreement'])} % of the window "
                    f"(u1, u2); adjoint vs NLP multipliers: gradient {_fmt(opt.get('gradient_vs_nlp_rel'))}, "
                    f"lambda(nu_0) {_fmt(opt.get('lambda0_vs_nlp_rel'))} (relative).",
                ]
        lines.append("")
    lines += ["## Figures", ""] + [f"![{p.stem}](figures/{p.name})" for p in images] + [""]
    path = out / "report.md"
    write_atomic_text(path, "\n".join(lines))
    return path
