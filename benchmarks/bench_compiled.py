"""Compiled NLP evaluation cached on disk: compile time against speed, first and second solve.

The multiple-shooting tether NLP (note's AM scenario, ``--intervals`` ZOH intervals, 2 RK4 steps
each), solved cold by IPOPT from the fixed-length guess: once evaluated by CasADi's virtual
machine, and for each ``--levels`` optimisation level once with an empty cache (code generation + gcc +
solve) and once more in a new build of the same structure (the library is loaded from the
cache: no compile). A fresh temporary cache is used per flag unless ``--cache DIR`` is given.
Printed: build time (of which generate / compile / load), solve time, time per Hessian and
per Jacobian evaluation, iterations and cost (identical up to rounding: the same NLP).

    OMP_NUM_THREADS=1 python benchmarks/bench_compiled.py [--intervals 300] [--levels 0 1 2]
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import common  # noqa: F401  (puts the package on the path)
from common import machine, table


def one(problem, guess, intervals: int, compile: bool, flag: str, label: str, sc) -> dict:
    from tetheropt.ocp.shooting import MultipleShooting

    start = time.perf_counter()
    ms = MultipleShooting(problem.ocp, intervals=intervals, substeps=2, compile=compile, compile_flags=(flag,))
    build = time.perf_counter() - start
    sol = ms.solve(guess)
    st = ms.solver.stats()
    info = ms.compile_info
    return {
        "case": label, "build_s": build,
        "generate_s": info.generate_s if info else 0.0, "compile_s": info.compile_s if info else 0.0,
        "load_s": info.load_s if info else 0.0, "cached": bool(info and info.cached),
        "compiled": bool(info and info.compiled), "solve_s": sol.solve_time, "iterations": sol.iterations,
        "hess_ms": 1e3 * st["t_wall_nlp_hess_l"] / max(1, st["n_call_nlp_hess_l"]),
        "jac_ms": 1e3 * st["t_wall_nlp_jac_g"] / max(1, st["n_call_nlp_jac_g"]),
        "cost": sol.cost * sc.reference_length_km**2, "status": sol.return_status,
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--intervals", type=int, default=300)
    ap.add_argument("--levels", nargs="+", type=int, default=[0, 1, 2], help="gcc -O levels")
    ap.add_argument("--cache", type=Path, default=None, help="cache folder (default: a fresh one per flag)")
    args = ap.parse_args()

    import os

    from tetheropt.ocp import compiled
    from tetheropt.tether.guess import fixed_length_guess
    from tetheropt.tether.rendezvous import build_problem
    from tetheropt.tether.scenario import load_scenario

    sc = load_scenario().updated({"tether.capture": "am"})
    problem = build_problem(sc)
    guess = fixed_length_guess(problem)
    rows = [one(problem, guess, args.intervals, False, "", "virtual machine", sc)]
    for flag in (f"-O{n}" for n in args.levels):
        with tempfile.TemporaryDirectory(prefix="tetheropt-bench-") as tmp:
            os.environ[compiled.CACHE_ENV] = str(args.cache or tmp)
            rows.append(one(problem, guess, args.intervals, True, flag, f"{flag}, first build", sc))
            rows.append(one(problem, guess, args.intervals, True, flag, f"{flag}, second build (cache)", sc))
    vm = rows[0]
    for r in rows:
        r["speedup"] = vm["solve_s"] / r["solve_s"]
    print(f"machine: {machine()}")
    print(f"multiple shooting, {args.intervals} ZOH intervals x 2 RK4 steps, cold IPOPT solve from the fixed-length guess")
    print(table(rows, [
        ("evaluation", "case", ""), ("build s", "build_s", "{:.2f}"), ("generate s", "generate_s", "{:.2f}"),
        ("gcc s", "compile_s", "{:.1f}"), ("load s", "load_s", "{:.3f}"), ("from cache", "cached", ""),
        ("solve s", "solve_s", "{:.3f}"), ("vs VM", "speedup", "{:.1f}x"), ("iterations", "iterations", ""),
        ("Hessian ms/call", "hess_ms", "{:.2f}"), ("Jacobian ms/call", "jac_ms", "{:.2f}"),
        ("J km^2 rad", "cost", "{:.9e}"), ("status", "status", ""),
    ]))


if __name__ == "__main__":
    main()
