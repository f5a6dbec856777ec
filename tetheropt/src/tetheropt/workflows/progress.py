"""Progress reports of long runs: a small callback interface.

Long functions (:func:`tetheropt.workflows.solve.solve_scenario`,
:func:`tetheropt.studies.multistart.run_multistart`,
:func:`tetheropt.studies.reproduce.run_reproduction`) accept ``progress``: a callable that
receives one :class:`Progress` per event. The default (``None``) is silent, so the Python API
prints nothing; the ``tetheropt`` command passes a printer that writes one line per event to
stderr (IPOPT iterations at most once a second) unless ``--quiet``::

    import tetheropt as to
    result = to.solve(sc, progress=lambda p: print(p.stage, p.message))

Stages: ``"ipopt"`` (an IPOPT iteration: ``step`` = iteration, ``total`` = ``solver.max_iter``),
``"refine"`` (a refinement iteration finished: ``step`` of at most ``total``), ``"verify"``
(the independent propagation starts), ``"start"`` (a multi-start run finished: ``step`` of
``total``), ``"case"`` (a sweep case finished), ``"reproduce"`` (a step of the reproduction),
``"sample"`` (a closed-loop control sample flown: ``step`` of ``total``).
A callback must be quick; an exception it raises stops the run.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Optional


@dataclass(frozen=True)
class Progress:
    """One progress event: what stage, a one-line message, and where in it (``step`` of
    ``total``, when known)."""

    stage: str
    message: str
    step: Optional[int] = None
    total: Optional[int] = None


ProgressCallback = Callable[[Progress], None]


def report(progress: Optional[ProgressCallback], stage: str, message: str, step: Optional[int] = None,
           total: Optional[int] = None) -> None:
    """Send one :class:`Progress` to ``progress`` (nothing if it is None)."""
    if progress is not None:
        progress(Progress(stage, message, step, total))


__all__ = ["Progress", "ProgressCallback", "report"]
