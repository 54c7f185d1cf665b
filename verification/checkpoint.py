"""Completed work of a long run kept on disk, so that an interrupted run resumes where it stopped.

A long command (``masv sweep``, ``masv greenrun``) writes each unit of work as it completes (a
batch of samples, one simulation) as one part file, atomically, into a folder of masv's own
(:func:`cache_root`: ``$XDG_CACHE_HOME/masv/<kind>``, else ``~/.cache/masv/<kind>``; never in the
user's folders).  The folder is named by the run's key (:func:`digest` of a document of everything
the results depend on), so the same command run again after a Ctrl-C, a kill or a lost worker
finds the completed work, and a command with any input changed finds none.  The command removes
the folder once its outputs are published (:meth:`PartStore.remove`).

A kill during the write of a part leaves only a temporary file (``masv.files.atomic_path``), never
half a part; the readers of the parts ignore anything they cannot read, and that work is done again.

Test hook: a store made with ``stop_env`` (``MASV_TEST_SWEEP_STOP_AFTER``,
``MASV_TEST_GREENRUN_STOP_AFTER``) sends SIGKILL to this process once that variable's number of
parts is written: a kill at a known point of the run, without clean-up.
"""
from __future__ import annotations

import contextlib
import hashlib
import os
import shutil
import signal
from pathlib import Path

from masv.files import atomic_path

#: The project's packages and the files whose content the results depend on (code and presets).
SOURCE_PACKAGES = ("masv", "fem_models", "multibody", "verification")
SOURCE_SUFFIXES = (".py", ".toml")
_SOURCE_ROOT = Path(__file__).resolve().parents[1]


def cache_root(kind: str) -> Path:
    """masv's own folder for the kept work of runs of one ``kind`` (``"sweeps"``, ``"greenruns"``)."""
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "masv" / kind


def digest(doc) -> str:
    """SHA-256 (hex) of the canonical JSON of ``doc`` (sorted keys, no blanks, no NaN)."""
    from .baseline import canonical_json

    return hashlib.sha256(canonical_json(doc).encode("ascii")).hexdigest()


def source_sha256(root: Path = _SOURCE_ROOT) -> str:
    """SHA-256 (hex) of the project's source (:data:`SOURCE_PACKAGES`: every ``.py`` and ``.toml``
    file, path and content): any edit of the code or of a shipped preset changes it."""
    h = hashlib.sha256()
    for pkg in SOURCE_PACKAGES:
        for p in sorted((root / pkg).rglob("*")):
            if p.suffix in SOURCE_SUFFIXES and p.is_file() and "__pycache__" not in p.parts:
                h.update(p.relative_to(root).as_posix().encode("utf-8") + b"\0")
                h.update(hashlib.sha256(p.read_bytes()).digest())
    return h.hexdigest()


def code_version() -> dict:
    """The code a result comes from: the project's version, its source (:func:`source_sha256`) and
    the versions of the packages that compute (``verification.report.provenance``)."""
    from .report.provenance import package_versions, project_version

    return {"project_version": project_version(), "source_sha256": source_sha256(), "packages": package_versions()}


class PartStore:
    """The part files of one run (``key``) of ``kind`` under ``root`` (default :func:`cache_root`)."""

    def __init__(self, kind: str, key: str, root: Path | None = None, stop_env: str | None = None):
        self.dir = Path(root or cache_root(kind)) / key[:32]
        self.written = 0
        self._stop_env = stop_env

    def paths(self, pattern: str) -> list[Path]:
        """The stored files matching ``pattern``, sorted (none when the folder does not exist)."""
        return sorted(self.dir.glob(pattern)) if self.dir.is_dir() else []

    @contextlib.contextmanager
    def write(self, name: str, suffix: str = ""):
        """Yield a temporary path; on success it becomes the part ``name``, atomically (module docstring)."""
        self.dir.mkdir(parents=True, exist_ok=True)
        with atomic_path(self.dir / name, suffix=suffix) as tmp:
            yield tmp
        self.written += 1
        stop = os.environ.get(self._stop_env) if self._stop_env else None
        if stop and self.written >= int(stop):
            os.kill(os.getpid(), signal.SIGKILL)

    def remove(self) -> None:
        with contextlib.suppress(OSError):
            shutil.rmtree(self.dir)


@contextlib.contextmanager
def kept_on_interrupt(store, say, what: str, run: str):
    """Say where the completed ``what`` are kept (``store.dir``) when the block is interrupted
    (Ctrl-C, SIGTERM, a lost scheduler), and let the exception go on."""
    try:
        yield
    except BaseException as exc:
        if store.dir.is_dir():
            say(f"\nthe completed {what} are kept in {store.dir}: the same command resumes {run} "
                f"({type(exc).__name__})")
        raise
