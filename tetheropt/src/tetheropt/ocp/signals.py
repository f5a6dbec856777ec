"""Ctrl-C and SIGTERM during a CasADi call: recorded, then raised when the call returns.

CasADi polls for signals inside its function evaluations (IPOPT's callbacks, CVODES' right-hand
sides, any compiled or virtual-machine :class:`casadi.Function`) and swallows the exception a
Python signal handler raises there: it logs ``KeyboardInterruptException`` and the computation
goes on, or it turns the interrupted evaluation into an error of its own (CVODES: a failed
right-hand side), so a Ctrl-C (or the SIGTERM handler of the command line) would be lost or
reported as a numerical failure.
:func:`recording_signals` wraps the current Python handlers of SIGINT and SIGTERM so that the
exception they raise is also kept in ``record.raised``; when the block ends it is raised
(``reraise=True``), or the caller acts on it (IPOPT's iteration callback stops the solve at the
next iteration, :mod:`tetheropt.ocp.transcription`). Only handlers that are Python functions are
wrapped, and only in the main thread (the only one where Python runs signal handlers).
"""

from __future__ import annotations

import signal
import threading
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any


class SignalRecord:
    """Where :func:`recording_signals` keeps the exception a signal handler raised."""

    def __init__(self) -> None:
        self.raised: BaseException | None = None

    def check(self) -> None:
        """Raise the recorded exception (once), if any."""
        if self.raised is not None:
            exc, self.raised = self.raised, None
            raise exc


@contextmanager
def recording_signals(record: Any = None, reraise: bool = True) -> Iterator[Any]:
    """Record the exception the SIGINT / SIGTERM handlers raise while the block runs (see the
    module docstring). ``record``: any object with a ``raised`` attribute (default a new
    :class:`SignalRecord`), yielded; ``reraise``: raise the recorded exception when the block
    ends normally."""
    record = SignalRecord() if record is None else record
    previous = {}
    if threading.current_thread() is threading.main_thread():
        for sig in (signal.SIGINT, signal.SIGTERM):
            handler = signal.getsignal(sig)
            if callable(handler):

                def recording(signum, frame, handler=handler):
                    try:
                        handler(signum, frame)
                    except BaseException as exc:
                        record.raised = exc
                        raise

                previous[sig] = handler
                signal.signal(sig, recording)
    try:
        yield record
    except BaseException as exc:
        # CasADi may turn the interrupted evaluation into its own error (CVODES: a failed
        # right-hand side, "CV_RHSFUNC_FAIL"): the interrupt is what happened
        if reraise and record.raised is not None and record.raised is not exc:
            recorded, record.raised = record.raised, None
            raise recorded from exc
        raise
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)
    if reraise and record.raised is not None:
        exc, record.raised = record.raised, None
        raise exc


__all__ = ["SignalRecord", "recording_signals"]
