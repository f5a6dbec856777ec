"""Where the cases of a sweep run: local worker processes or an existing Dask cluster.

Both backends receive the same task function (:func:`tetheropt.studies.sweep.run_case`) with plain data
(a scenario dict and the output folder) and return futures; the sweep loop
(:func:`tetheropt.studies.sweep.run_sweep`) is the same for both. Workers write the case folders
themselves, so with Dask every worker must see the output folder at the same path (a shared
filesystem; on one machine, trivially) and have ``tetheropt`` installed. Run Dask workers with
one thread each (``dask worker ADDRESS --nthreads 1``): IPOPT's MUMPS is not thread-safe, and
``run_case`` serialises solves within a process.
"""

from __future__ import annotations

import multiprocessing
import os
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from typing import Any, Callable, Iterable, Optional


class LocalBackend:
    """``workers`` processes on this machine (default: all cores), started with ``spawn``."""

    def __init__(self, workers: Optional[int] = None) -> None:
        self.workers = int(workers or os.cpu_count() or 1)
        if self.workers < 1:
            raise ValueError(f"--workers must be >= 1, got {workers}")
        # spawn: a fresh interpreter per worker, nothing of the parent's CasADi/IPOPT state is forked
        self.pool = ProcessPoolExecutor(max_workers=self.workers, mp_context=multiprocessing.get_context("spawn"))

    def describe(self) -> str:
        return f"local pool of {self.workers} worker process(es)"

    def submit(self, fn: Callable, *args: Any):
        return self.pool.submit(fn, *args)

    def wait_first(self, futures: Iterable) -> set:
        done, _ = wait(list(futures), return_when=FIRST_COMPLETED)
        return done

    def fatal(self, exc: BaseException) -> bool:
        """A dead worker breaks the whole pool: stop rather than record every case as failed."""
        return isinstance(exc, BrokenProcessPool)

    def cancel(self, futures: Iterable) -> None:
        for f in futures:
            f.cancel()

    def close(self) -> None:
        self.pool.shutdown(wait=True, cancel_futures=True)

    def __enter__(self) -> "LocalBackend":
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()


class DaskBackend:
    """An existing Dask distributed scheduler at ``address`` (needs ``tetheropt[dask]``)."""

    def __init__(self, address: str) -> None:
        try:
            from distributed import Client
        except ImportError as exc:  # pragma: no cover - depends on the installation
            raise ValueError("--scheduler needs Dask distributed: pip install 'tetheropt[dask]'") from exc
        self.address = address
        try:
            self.client = Client(address, set_as_default=False, timeout="20s")
        except OSError as exc:
            raise ValueError(f"cannot connect to the Dask scheduler at {address}: {exc}") from exc

    def describe(self) -> str:
        n = sum(self.client.nthreads().values())
        return f"Dask cluster at {self.address} ({n} worker thread(s))"

    def submit(self, fn: Callable, *args: Any):
        return self.client.submit(fn, *args, pure=False)

    def wait_first(self, futures: Iterable) -> set:
        from distributed import wait as dask_wait

        with self.client.as_current():  # the client is not made the global default
            done, _ = dask_wait(list(futures), return_when="FIRST_COMPLETED")
        return set(done)

    def fatal(self, exc: BaseException) -> bool:
        """A lost worker is retried by Dask; what reaches us is one case's failure, not fatal."""
        return False

    def cancel(self, futures: Iterable) -> None:
        futures = list(futures)
        if futures:
            self.client.cancel(futures)

    def close(self) -> None:
        self.client.close()

    def __enter__(self) -> "DaskBackend":
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()


def make_backend(workers: Optional[int] = None, scheduler: Optional[str] = None):
    """The Dask backend if ``scheduler`` is given, else the local process pool."""
    if scheduler:
        if workers:
            raise ValueError("give --workers or --scheduler, not both (a Dask cluster sizes itself)")
        return DaskBackend(scheduler)
    return LocalBackend(workers)


__all__ = ["LocalBackend", "DaskBackend", "make_backend"]
