"""Worker processes of a run (issue 12): independent steps on the machine's second core.

A step that needs only its (picklable) inputs runs in a spawned process while the main process
goes on: V9's step simulation (:mod:`verification.suite.time_response`) and the FE-only checks V3
(the yardstick beam) and V4 (:mod:`verification.suite.fem`).  The worker runs the same code on the
same inputs with the same Exudyn module (fast or checked, as the main process), so its results are
bit-identical to running the step in the main process (tested).  ``MASV_SERIAL=1`` or a one-core
machine runs every step in the main process.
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


class Pending:
    """``fn(*args)`` running in a spawned worker process; :meth:`result` waits for it (and re-raises
    its exception), :meth:`close` ends the worker (also when the run stops before it is needed)."""

    def __init__(self, fn, *args):
        import multiprocessing

        self._pool = multiprocessing.get_context("spawn").Pool(1, initializer=_init, initargs=(_exudyn_fast(),))
        self._job = self._pool.apply_async(fn, args)

    def result(self):
        try:
            return self._job.get()
        finally:
            self.close()

    def close(self) -> None:
        if self._pool is not None:
            self._pool.terminate()
            self._pool.join()
            self._pool = None


def start(fn, *args) -> Pending | None:
    """``Pending(fn, *args)`` when :func:`parallel`, else None (the caller runs the step itself)."""
    return Pending(fn, *args) if parallel() else None
