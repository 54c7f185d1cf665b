"""The measured figures of the benchmarks: ``benchmarks/RESULTS.md``, one section per benchmark.

A benchmark does not write its figures into prose that ages: it calls :func:`run` (or
:func:`record`), which replaces its own section of ``RESULTS.md`` with what it printed, the command
that regenerates it, the source revision and the machine.  Other sections are kept as they are.

The file is replaced atomically (``masv.files.atomic_write_text``: written beside it, then moved
over it) under an exclusive
``flock`` of a lock file beside it, so two benchmarks finishing at once both land and a kill leaves
the old or the new file, never half of one.

A section is delimited by ``<!-- section: NAME -->`` and ``<!-- end section: NAME -->``; a section
that is not there yet is appended.  ``MASV_BENCH_RESULTS=0`` in the environment writes nothing, and
``MASV_BENCH_RESULTS=FILE`` writes to another file (for trial runs that should not replace the
recorded figures).
"""
from __future__ import annotations

import contextlib
import datetime
import fcntl
import io
import os
import platform
import re
import shlex
import subprocess
import sys
from pathlib import Path

from masv.files import atomic_write_text

#: The results file next to this module.
RESULTS = Path(__file__).with_name("RESULTS.md")

HEADER = """# Benchmark results

Measured figures of the scripts in `benchmarks/`.  Each section is written by the benchmark that
measures it (`benchmarks/results.py`): run the command a section names to regenerate it.  Wall
times depend on the machine and on what else runs on it; CPU times and ratios taken within one run
are the steadier figures.
"""


def _begin(name: str) -> str:
    return f"<!-- section: {name} -->"


def _end(name: str) -> str:
    return f"<!-- end section: {name} -->"


def revision(repo: Path | None = None) -> str:
    """Short git revision of the source tree, with ``+changes`` when the tree has uncommitted edits."""
    repo = repo or Path(__file__).resolve().parent.parent
    try:
        rev = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=repo, capture_output=True,
                             text=True, check=True, timeout=10).stdout.strip()
        dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"], cwd=repo,
                               capture_output=True, text=True, check=True, timeout=10).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        return "unknown (not a git checkout)"
    return rev + (" +changes" if dirty else "")


def machine() -> str:
    """One line: OS and architecture, CPU model, cores, Python, and the 1-min run-queue length."""
    cpu = platform.processor() or "unknown CPU"
    with contextlib.suppress(OSError):
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    queue = f", 1-min run queue {os.getloadavg()[0]:.1f}" if hasattr(os, "getloadavg") else ""
    return (f"{platform.system()} {platform.machine()}, {cpu}, {os.cpu_count()} logical cores, "
            f"Python {platform.python_version()}{queue}")


def section(name: str, title: str, body: str, command: str, *, rev: str | None = None,
            where: str | None = None, when: str | None = None) -> str:
    """The markdown of one section, delimited so that :func:`replace_section` finds it again."""
    when = when or datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M UTC")
    return "\n".join([
        _begin(name), f"## {title}", "",
        f"- Regenerate: `{command}`",
        f"- Source revision: {rev or revision()}",
        f"- Measured: {when}",
        f"- Machine: {where or machine()}", "",
        body.rstrip(), _end(name)]) + "\n"


def replace_section(text: str, name: str, new: str) -> str:
    """``text`` with the section ``name`` replaced by ``new`` (appended when it is not there)."""
    pattern = re.compile(re.escape(_begin(name)) + r".*?" + re.escape(_end(name)) + r"\n?", re.S)
    if pattern.search(text):
        return pattern.sub(lambda _m: new, text, count=1)
    return text.rstrip("\n") + "\n\n" + new


def record(name: str, title: str, body: str, command: str, *, path: Path = RESULTS, **meta) -> Path:
    """Replace the section ``name`` of ``path`` (``RESULTS.md``) with ``body``; returns the path.

    ``meta`` goes to :func:`section` (``rev``, ``where``, ``when``; by default this checkout's
    revision, this machine and now).
    """
    path = Path(path)
    new = section(name, title, body, command, **meta)
    lock = path.with_name(f".{path.name}.lock")
    with open(lock, "a") as lk:
        fcntl.flock(lk, fcntl.LOCK_EX)
        old = path.read_text(encoding="utf-8") if path.exists() else HEADER
        atomic_write_text(path, replace_section(old, name, new))
    return path


class _Tee(io.TextIOBase):
    """A text stream that writes to another one and keeps a copy."""

    def __init__(self, out):
        self.out, self.copy = out, io.StringIO()

    def write(self, s):
        self.copy.write(s)
        return self.out.write(s)

    def flush(self):
        self.out.flush()


def run(main, name: str | None, title: str, argv=None) -> int:
    """Run a benchmark's ``main(argv)``, print as usual, and record what it printed as section ``name``.

    ``name=None`` (an internal child process, or a mode that measures nothing) only runs ``main``.
    Nothing is recorded when ``main`` raises or returns a non-zero code, or when
    ``MASV_BENCH_RESULTS=0`` (``MASV_BENCH_RESULTS=FILE`` records into ``FILE``).
    """
    argv = sys.argv[1:] if argv is None else list(argv)
    target = os.environ.get("MASV_BENCH_RESULTS") or RESULTS
    if name is None or target == "0":
        return int(main(argv) or 0)
    tee = _Tee(sys.stdout)
    with contextlib.redirect_stdout(tee):
        code = int(main(argv) or 0)
    if code == 0:
        script = Path(sys.argv[0]).name if sys.argv and sys.argv[0].endswith(".py") else f"{name}.py"
        command = shlex.join(["python", f"benchmarks/{script}", *argv])
        body = "```text\n" + tee.copy.getvalue().rstrip() + "\n```"
        where = record(name, title, body, command, path=Path(target))
        print(f"results: section '{name}' of {where} replaced", file=sys.stderr)
    return code
