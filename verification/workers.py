"""Worker processes of a run: independent steps on the machine's second core.

A step that needs only its (picklable) inputs runs in a spawned process while the main process
goes on: V9's step simulation (:mod:`verification.suite.time_response`) and the FE-only checks V3
(the yardstick beam) and V4 (:mod:`verification.suite.fem`).  The worker runs the same code on the
same inputs with the same Exudyn module (fast or checked, as the main process), so its results are
bit-identical to running the step in the main process (tested).  ``MASV_SERIAL=1`` or a one-core
machine runs every step in the main process.

A run uses ONE :class:`Worker` for all its steps, which run there one after another in the order
they were submitted: on two cores a second worker process would only compete with the main
process, and each spawned process pays its own imports (numpy, scipy, NGSolve, Exudyn: about 3 s of
CPU).
"""
from __future__ import annotations

import os
import sys


def parallel() -> bool:
    """Whether steps go to worker processes (two cores or more, and not ``MASV_SERIAL=1``)."""
    return (os.cpu_count() or 1) > 1 and os.environ.get("MASV_SERIAL", "") != "1"


def _exudyn_fast() -> bool:
    """Whether this process uses (or will use) Exudyn's fast module."""
    if "exudyn" in sys.modules:
        return "exudyn.exudynCPPfast" in sys.modules
    return bool(getattr(sys, "exudynFast", False))


def _init(exudyn_fast: bool) -> None:
    if exudyn_fast:                 # decided before the worker's first `import exudyn`
        sys.exudynFast = True


class Worker:
    """One spawned worker process; the steps submitted to it run one after another, in the order of
    :meth:`submit`.  :meth:`close` ends the process (also when the run stops before a result is
    needed)."""

    def __init__(self):
        import multiprocessing

        self._pool = multiprocessing.get_context("spawn").Pool(1, initializer=_init, initargs=(_exudyn_fast(),))

    def submit(self, fn, *args) -> "Pending":
        return Pending(fn, *args, worker=self)

    def close(self) -> None:
        if self._pool is not None:
            self._pool.terminate()
            self._pool.join()
            self._pool = None


class Pending:
    """``fn(*args)`` running in a worker process; :meth:`result` waits for it (and re-raises its
    exception).  Without ``worker`` the step gets a worker process of its own, which :meth:`result`
    and :meth:`close` end; a shared ``worker`` is left to its owner."""

    def __init__(self, fn, *args, worker: Worker | None = None):
        self._own = worker is None
        self._worker = Worker() if worker is None else worker
        self._job = self._worker._pool.apply_async(fn, args)

    def result(self):
        try:
            return self._job.get()
        finally:
            self.close()

    def close(self) -> None:
        if self._own:
            self._worker.close()


def start(fn, *args, worker: Worker | None = None) -> Pending | None:
    """``fn(*args)`` in ``worker`` (or a worker of its own) when :func:`parallel`, else None (the
    caller runs the step itself)."""
    return Pending(fn, *args, worker=worker) if parallel() else None


def run_worker() -> Worker | None:
    """The one worker process of a run when :func:`parallel`, else None."""
    return Worker() if parallel() else None
