"""Completed samples of a sweep kept on disk, so that an interrupted sweep resumes.

As each batch of samples comes back from the workers its outputs are written, atomically, as one
``.npz`` part file (sample indices, outputs, error texts, CPU seconds) into a folder of masv's own
(:func:`checkpoint_root`: ``$XDG_CACHE_HOME/masv/sweeps``, else ``~/.cache/masv/sweeps``; never in
the user's folders).  The folder is named by the key of the sweep: the case as written (the V11
key document, :func:`verification.baseline.key_document`), the settings, the parameters, the
exact sample values and the output columns.  A run of the same command after a Ctrl-C, a kill or
a lost client finds the folder, takes the samples it holds and evaluates only the others; each
sample's outputs depend only on its values, so the table is the one an uninterrupted run writes
(tested).  The folder is removed once the sweep's outputs are published.

A part file that cannot be read (a kill during its write leaves only a temporary, never half a
part) is ignored and its samples are evaluated again.  The folder, the atomic writes and the
removal are :mod:`verification.checkpoint`'s, shared with ``masv greenrun``.

Test hook: ``MASV_TEST_SWEEP_STOP_AFTER=K`` sends SIGKILL to this process after K parts are
written.
"""
from __future__ import annotations

import hashlib
import os
from pathlib import Path

import numpy as np

from ..checkpoint import PartStore, cache_root, digest

FORMAT = "masv-sweep-part"
STOP_ENV = "MASV_TEST_SWEEP_STOP_AFTER"


def checkpoint_root() -> Path:
    return cache_root("sweeps")


def sweep_key(case, quick: bool, params, values: np.ndarray, out_cols) -> str:
    """SHA-256 (hex) of what a sweep's rows depend on (module docstring)."""
    from ..baseline import key_document

    doc = {"format": FORMAT, "case": key_document(case, quick), "quick": bool(quick),
           "parameters": [repr(p) for p in params], "columns": list(out_cols),
           "values_sha256": hashlib.sha256(np.ascontiguousarray(values, dtype=float).tobytes()).hexdigest(),
           "shape": list(np.shape(values))}
    return digest(doc)


class Checkpoint:
    """The part files of one sweep (``key``) under ``root``."""

    def __init__(self, key: str, root: Path | None = None):
        self._store = PartStore("sweeps", key, root, stop_env=STOP_ENV)
        self.dir = self._store.dir

    def load(self, n: int, n_cols: int) -> list:
        """The stored parts as ``(indices, outputs, errors, (cpu_s, thread_cpu_s))``, each sample once."""
        parts, seen = [], set()
        for p in self._store.paths("part-*.npz"):
            try:
                with np.load(p, allow_pickle=False) as d:
                    idx, out = d["indices"].astype(int), d["outputs"]
                    err, cpu = [str(e) for e in d["errors"]], tuple(float(x) for x in d["cpu"])
            except Exception:                 # noqa: BLE001 - an unreadable part: its samples run again
                continue
            if out.shape != (idx.size, n_cols) or len(err) != idx.size or idx.size == 0 \
                    or idx.min() < 0 or idx.max() >= n or seen & set(idx.tolist()):
                continue
            seen.update(idx.tolist())
            parts.append((idx, out, err, cpu))
        return parts

    def add(self, part) -> None:
        """Write one part (atomically)."""
        idx, out, err, cpu = part
        name = f"part-{int(np.min(idx)):09d}-{os.getpid()}-{self._store.written}.npz"
        with self._store.write(name, suffix=".npz") as tmp:
            np.savez(tmp, indices=np.asarray(idx, dtype=np.int64), outputs=np.asarray(out, dtype=float),
                     errors=np.asarray(list(err), dtype=str), cpu=np.asarray(cpu, dtype=float))

    def remove(self) -> None:
        self._store.remove()
