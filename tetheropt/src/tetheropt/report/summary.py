"""Plain-text summary of a result (what the CLI prints), drawn from the saved data only."""

from __future__ import annotations

from ..io.results import RendezvousResult
from ..tether.metrics import THRESHOLDS_M


def _fmt_list(values, fmt: str = "{:.1f}") -> str:
    return ", ".join("-" if v is None else fmt.format(v) for v in values)


def capture_name(result: RendezvousResult) -> str:
    node, n = result.summary["capture_node"], result.summary["n_segments"]
    if node == n:
        return f"tip (mass {node} of {n})"
    if node == 1:
        return f"actuator mass (mass 1 of {n})"
    return f"mass {node} of {n}"


def summary_table(result: RendezvousResult) -> str:
    """Readable multi-line summary: status, cost, verification, metrics in physical units."""
    s, sv, m = result.summary, result.solver, result.mesh
    ver = s["verification"]
    col = s["metrics"]["collocated"]
    prop = s["metrics"].get("propagated", {})
    lines = [
        f"scenario        {result.scenario.get('name')}: capture at {capture_name(result)}",
        f"mesh            {m['scheme'].upper()}, {len(m['degrees'])} interval(s), degree(s) "
        f"{_fmt_list(sorted(set(m['degrees'])), '{:d}')}, {sum(m['degrees']) + 1} state nodes",
        f"solver          {sv['status']} ({'converged' if sv['success'] else 'FAILED'}), "
        f"{sv['iterations']} iterations, setup {sv['setup_time_s']:.2f} s, solve {sv['solve_time_s']:.2f} s",
        f"cost J (Eq. 17) {s['cost_km2_rad']:.6g} km^2 rad",
    ]
    verdict = "VERIFIED" if ver["verified"] else "NOT VERIFIED"
    lines.append(
        f"verification    {verdict}: max |d_propagated - d_collocated| = {ver['max_distance_diff_m']:.3g} m "
        f"(tolerance {ver['tolerance_m']:g} m); {ver['method']}"
    )
    if "max_distance_diff_clipped_m" in ver:
        lines.append(
            f"                with tensions clipped to their bounds: {ver['max_distance_diff_clipped_m']:.3g} m "
            f"({'realizable' if ver.get('realizable') else 'NOT realizable open-loop'})"
        )
    if "refinement" in s:
        ref = s["refinement"]
        lines.append(f"refinement      {'converged' if ref['converged'] else 'NOT converged'}: {ref['reason']}")
        lines.append(f"  {'it':>3s} {'intervals':>9s} {'nodes':>6s} {'cost (L^2 rad)':>15s} {'max defect':>11s} "
                     f"{'mismatch (m)':>12s} {'ctrl excursion':>14s} {'NLP it':>7s} {'solve s':>8s}")
        for h in result.history:
            lines.append(
                f"  {h['iteration']:3d} {h['intervals']:9d} {h['nodes']:6d} {h['cost']:15.6g} {h['max_defect']:11.3g} "
                f"{h['propagated_mismatch']:12.3g} {h.get('max_control_violation', float('nan')):14.3g} "
                f"{h['nlp_iterations']:7d} {h['solve_time_s']:8.2f}"
            )
    if "costates" in s:
        c = s["costates"]
        lines.append(
            f"costates        Hamiltonian check max |dH/dnu - dH/dnu explicit| = {c['max_abs']:.3g} "
            f"({c['max_rel']:.3g} relative; interior nodes {c['interior_max_rel']:.3g})"
        )
    lines.append("")
    lines.append(f"{'proximity':34s}{'collocated':>14s}{'propagated':>14s}")
    cp, pp = col["proximity"], prop.get("proximity", {})

    def row(label: str, key: str, fmt: str) -> None:
        a = fmt.format(cp[key]) if key in cp else "-"
        b = fmt.format(pp[key]) if key in pp else "-"
        lines.append(f"{label:34s}{a:>14s}{b:>14s}")

    row("min distance (m)", "min_distance_m", "{:.3f}")
    for thr in THRESHOLDS_M:
        key = f"{thr:g}m"
        row(f"time below {thr:g} m (min)", f"minutes_below_{key}", "{:.2f}")
        row(f"  separate approaches below {thr:g} m", f"approaches_below_{key}", "{:d}")
    lines.append("")
    t = col["tension"]
    lines += [
        f"segment lengths (km)              min {_fmt_list(col['length_km']['min'])}; "
        f"max {_fmt_list(col['length_km']['max'])}",
        f"total tether length, max (km)     {col['total_length_max_km']:.1f}",
        f"max reel rate (m/s)               {_fmt_list(col['reel_rate_max_m_s'])} "
        f"(while < 40 m: {_fmt_list(col['reel_rate_max_below_40m_m_s'])})",
        f"tension (nondim.)                 min {_fmt_list(t['min'], '{:.3g}')}; max {_fmt_list(t['max'], '{:.3g}')}",
        f"tension (N)                       min {_fmt_list(t['min_N'], '{:.3g}')}; max {_fmt_list(t['max_N'], '{:.3g}')}",
        f"time at a tension bound (%)       {_fmt_list([100 * v for v in t['fraction_at_bounds']])}",
    ]
    if t["min_between_nodes"] < result.scenario["tether"]["tension_bounds"][0]:
        lines.append(
            f"warning: the control polynomial dips to {t['min_between_nodes']:.3g} between nodes, below the "
            "lower tension bound (bounds hold at the nodes only)"
        )
    lines.append("metrics shown as collocated (state polynomial) and propagated (independent DOP853 run)")
    return "\n".join(lines)
