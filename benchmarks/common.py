"""Shared helpers of the benchmark scripts: repeated timing with the median, and plain tables."""

from __future__ import annotations

import os
import platform
import resource
import statistics
import subprocess
import sys
import time
from pathlib import Path
from typing import Callable, Sequence

# run from a checkout without installing: the package's src/ and this folder on the path
_HERE = Path(__file__).resolve().parent
for _p in (_HERE, _HERE.parent / "tetheropt" / "src"):
    if str(_p) not in sys.path:
        sys.path.insert(0, str(_p))


def median_of(runs: Sequence[dict], keys: Sequence[str]) -> dict:
    """The first run's fields, with the median over all runs of the timing ``keys``."""
    out = dict(runs[0])
    for k in keys:
        out[k] = statistics.median(r[k] for r in runs)
    out["repeats"] = len(runs)
    return out


def repeat(fn: Callable[[], dict], repeats: int, keys: Sequence[str] = ("setup_s", "solve_s")) -> dict:
    return median_of([fn() for _ in range(max(1, repeats))], keys)


def table(rows: Sequence[dict], columns: Sequence[tuple[str, str, str]]) -> str:
    """Markdown table; ``columns`` are ``(header, key, format)``."""
    head = "| " + " | ".join(h for h, _, _ in columns) + " |"
    rule = "|" + "|".join("---" for _ in columns) + "|"
    lines = [head, rule]
    for r in rows:
        cells = []
        for _, key, fmt in columns:
            v = r.get(key)
            cells.append("-" if v is None else (fmt.format(v) if fmt else str(v)))
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def machine() -> str:
    import casadi

    cpu = platform.processor() or platform.machine()
    try:
        with open("/proc/cpuinfo") as fh:
            for line in fh:
                if line.startswith("model name"):
                    cpu = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    threads = os.environ.get("OMP_NUM_THREADS", "unset")
    return (
        f"{cpu}, {os.cpu_count()} cores, Python {platform.python_version()}, CasADi {casadi.__version__}"
        f" (IPOPT + MUMPS), OMP_NUM_THREADS={threads}"
    )


def child(args: list[str], cwd: str, env: dict | None = None) -> tuple[float, float, int]:
    """Wall and CPU (user + system) time of one child process, and its exit code."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t = time.perf_counter()
    rc = subprocess.run(args, cwd=cwd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=env).returncode
    wall = time.perf_counter() - t
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return wall, (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime), rc
