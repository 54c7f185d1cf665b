"""Writing the report directory: never delete a user's file, publish in one atomic step.

Rules
-----
* ``--out DIR`` is replaced only when this tool wrote it: it holds the marker file ``.masv-report``
  (JSON: tool, schema, version, created, the list of files the tool wrote, ``owns_directory``) and
  nothing but those files.  A report directory of the previous version (no marker, only
  ``results.json`` of schema "masv-verify", ``report.html``, ``report.txt`` and ``<case>/*.png``) counts
  as written by the tool.  Anything else that is not empty is refused (``ValidationError``, exit 2)
  before any work.
* ``--force`` on such a directory *merges*: the report's own files are written into it one by one
  (each atomically), no other file is touched or removed, and a file of the same name that the tool
  did not write is refused.  The marker then says ``owns_directory: false``, so later runs merge
  again (they never swap, which would move the user's files away).  ``--out $PWD --force`` is safe.
* Publishing (new or replaced directory) builds the complete report in a temporary sibling
  ``.<name>.masv-tmp.<pid>.<token>`` and publishes it with ONE atomic operation:
  ``renameat2(RENAME_EXCHANGE)`` (Linux, via ctypes) when ``DIR`` exists, ``rename`` when it does not.
  The exchanged-out old report is then removed.  A kill at any point leaves the old or the new
  report complete under ``DIR``.  Where ``renameat2`` is missing (other systems, some file systems)
  the old directory is renamed aside (``.<name>.masv-old.<pid>.<token>``) and the new one renamed in;
  a run killed between the two is repaired by the next run (the aside copy is renamed back).
* A lock serialises runs publishing into the same ``DIR``: ``fcntl.flock`` on the folder that
  holds ``DIR`` (for a merged directory, on ``DIR`` itself, which is never swapped), opened
  read-only: no lock file is created, beside ``DIR`` or anywhere in the user's folders.  Where a
  folder cannot be opened for it, the lock is a file in a folder of masv's own in the system's
  temporary directory (:func:`lock_fallback_dir`).  The second run waits (``progress`` says so)
  and then replaces the first one's report.  Holding the lock, a run removes the temporaries of
  dead runs (nobody else can be writing them) before it writes its own, and the lock files
  ``.<name>.masv-lock`` that earlier versions left beside ``DIR``.
* ``--json FILE`` is written after the report is published; if that fails, the report stays and a
  ``ValidationError("--json", ...)`` says so.
* Signals: a handler that raises (``KeyboardInterrupt``, ``SystemExit``) gets the temporaries
  removed by ``write_report`` itself; a handler that ends the process otherwise calls
  ``cleanup_temporaries()`` first.

Test hook: ``MASV_TEST_STOP_AT=<stage>`` (one of ``STAGES``) with ``MASV_TEST_STOP_SIGNAL`` =
``INT``/``TERM``/``KILL`` (default) or ``SLEEP`` (``MASV_TEST_SLEEP`` seconds, default 30) makes the
publisher signal itself or pause at that stage; ``MASV_TEST_NO_EXCHANGE=1`` forces the fallback.
"""
from __future__ import annotations

import contextlib
import ctypes
import errno
import fcntl
import json
import os
import secrets
import shutil
import signal
import time
from pathlib import Path

from masv.files import atomic_write_bytes, atomic_write_text
from masv.validation import ValidationError

from ..checks import CaseResult
from .html_report import render_figures, render_html
from .results_json import SCHEMA_NAME, SCHEMA_VERSION, document_text, results_to_json
from .text_report import text_report

MARKER = ".masv-report"
TOOL = "masv-xverify"
REPORT_FILES = ("results.json", "report.html", "report.txt")

#: Points of the publisher where the test hook can stop it, in order.
STAGES = ("locked", "temp-created", "figures-written", "files-written", "marker-written", "old-moved-aside",
          "exchanged", "old-removed", "json-written")

_ACTIVE: set[Path] = set()          # temporaries of this process, for cleanup_temporaries()


# --------------------------------------------------------------------------- inspection

def _tmp_prefix(out: Path) -> str:
    return f".{out.name}.masv-tmp."


def _old_prefix(out: Path) -> str:
    return f".{out.name}.masv-old."


#: The lock file name of earlier versions inside a merged directory (removed when found).
MERGE_LOCK = ".masv-lock"


def lock_target(out_dir, mode: str = "replace") -> Path:
    """What a run publishing ``out_dir`` locks: the folder holding it, or for a merged directory
    (never swapped) the directory itself."""
    out = Path(out_dir).absolute()
    return out if mode == "merge" else out.parent


def lock_fallback_dir() -> Path:
    """masv's own folder for lock files where a folder cannot be locked directly."""
    import tempfile
    return Path(tempfile.gettempdir()) / f"masv-locks-{os.getuid()}"


def _legacy_lock(p: Path) -> bool:
    """A lock file of an earlier version: a small regular file holding a process id (or nothing)."""
    try:
        if p.is_symlink() or not p.is_file() or p.stat().st_size > 64:
            return False
        return p.read_text(encoding="ascii", errors="replace").strip().isdigit() or p.stat().st_size == 0
    except OSError:
        return False


def _read_marker(d: Path) -> dict | None:
    try:
        m = json.loads((d / MARKER).read_text(encoding="utf-8"))
    except (OSError, ValueError, UnicodeDecodeError):
        return None
    if not (isinstance(m, dict) and m.get("tool") == TOOL and isinstance(m.get("files"), list)
            and all(isinstance(f, str) for f in m["files"])):
        return None
    return m


def _tree(d: Path) -> tuple[set[str], set[str]]:
    """(files, directories) under ``d`` as relative POSIX paths (symlinks count as files)."""
    files, dirs = set(), set()
    for root, dnames, fnames in os.walk(d):
        r = Path(root).relative_to(d)
        for n in list(dnames):
            p = Path(root) / n
            if p.is_symlink():
                files.add((r / n).as_posix())
                dnames.remove(n)
            else:
                dirs.add((r / n).as_posix())
        files.update((r / n).as_posix() for n in fnames)
    return files, dirs


def _parents(rel: set[str]) -> set[str]:
    out = set()
    for f in rel:
        p = Path(f).parent
        while str(p) != ".":
            out.add(p.as_posix())
            p = p.parent
    return out


def _foreign(d: Path, owned: set[str]) -> list[str]:
    """Paths under ``d`` that are not in ``owned`` (nor the marker, nor their parent folders)."""
    files, dirs = _tree(d)
    return sorted((files - owned - {MARKER}) | (dirs - _parents(owned)))


def _legacy_report(d: Path) -> bool:
    """A report directory of the previous version (before the marker): only results.json with
    schema "masv-verify", report.html, report.txt and folders of PNG files."""
    try:
        doc = json.loads((d / "results.json").read_text(encoding="utf-8"))
    except (OSError, ValueError, UnicodeDecodeError):
        return False
    if not (isinstance(doc, dict) and doc.get("schema") == SCHEMA_NAME):
        return False
    files, dirs = _tree(d)
    top = {f for f in files if "/" not in f}
    deep = files - top
    return (top <= set(REPORT_FILES) and all(f.count("/") == 1 and f.endswith(".png") for f in deep)
            and all("/" not in x for x in dirs))


def _is_results_json(p: Path) -> bool:
    """Whether the file ``p`` is a "masv-verify" JSON document (one masv wrote)."""
    try:
        if p.stat().st_size > 256 * 2**20:
            return False
        doc = json.loads(p.read_text(encoding="utf-8"))
    except (OSError, ValueError, UnicodeDecodeError):
        return False
    return isinstance(doc, dict) and doc.get("schema") == SCHEMA_NAME


def _refusal(out: Path, why: str) -> ValidationError:
    return ValidationError("--out", f"{out} {why}; refusing to replace it (nothing of yours is deleted). "
                                    "Choose another --out, or pass --force to write masv's files into "
                                    "it and leave every other file alone")


def inspect_out(out_dir, force: bool = False) -> str:
    """How a report would be written to ``out_dir``: "new", "replace" or "merge".

    Raises
    ------
    ValidationError
        (field ``--out``) when ``out_dir`` is a file, or a non-empty directory this tool did not
        write (or one it wrote that now also holds other files) and ``force`` is false.
    """
    out = Path(out_dir)
    if out.is_symlink():
        if not out.is_dir():
            raise ValidationError("--out", f"{out} is a symbolic link that does not lead to a directory")
        if not force:
            raise _refusal(out, "is a symbolic link")
        return "merge"
    if not out.exists():
        return "new"
    if not out.is_dir():
        raise ValidationError("--out", f"{out} exists and is not a directory; expected a report directory")
    try:
        empty = next(out.iterdir(), None) is None
    except OSError as exc:
        raise ValidationError("--out", f"cannot read directory {out} ({exc.strerror})") from exc
    if empty:
        return "replace"
    marker = _read_marker(out)
    if marker is not None and marker.get("owns_directory") is False:
        return "merge"                               # the user once merged into this directory
    if marker is None and not _legacy_report(out):
        if force:
            return "merge"
        raise _refusal(out, "is a non-empty directory that masv did not write (no " + MARKER + " marker)")
    if marker is not None:
        extra = _foreign(out, set(marker["files"]))
        if extra:
            if force:
                return "merge"
            shown = ", ".join(extra[:5]) + (", ..." if len(extra) > 5 else "")
            raise _refusal(out, f"is a masv report that also holds files masv did not write ({shown})")
    return "replace"


def _existing_ancestor(p: Path) -> Path:
    p = p.absolute()
    while not p.exists() and p != p.parent:
        p = p.parent
    return p


def _check_creatable(path: Path, field: str) -> None:
    """``path``'s folder exists and is writable, or can be created in a writable folder."""
    anc = _existing_ancestor(path.parent)
    if not anc.is_dir():
        raise ValidationError(field, f"cannot create {path}: {anc} is not a directory")
    if not os.access(anc, os.W_OK | os.X_OK):
        raise ValidationError(field, f"cannot write {path}: directory {anc} is not writable")


def preflight(out_dir, json_path=None, force: bool = False) -> str | None:
    """Check every output path before any work; return the mode of ``out_dir`` (or None).

    ``out_dir``: a new directory in a writable (or creatable) parent, a directory this tool wrote,
    or with ``force`` any directory the user can write into.  ``json_path``: not a directory, in a
    writable (or creatable) folder, not inside ``out_dir`` (the report has its own results.json).

    Raises
    ------
    ValidationError
        Field ``--out`` or ``--json``, saying what is wrong and what was expected.
    """
    mode = None
    if out_dir is not None:
        out = Path(out_dir)
        if str(out_dir) == "" or out.absolute() == out.absolute().parent:
            raise ValidationError("--out", f"{str(out_dir)!r} cannot be a report directory")
        mode = inspect_out(out, force)
        if mode == "merge":
            if not os.access(out, os.W_OK | os.X_OK):
                raise ValidationError("--out", f"cannot write into {out}: not writable")
        else:
            _check_creatable(out.absolute(), "--out")
    if json_path is not None:
        jp = Path(json_path)
        if str(json_path) == "" or jp.is_dir():
            raise ValidationError("--json", f"{jp} is a directory; expected a file name")
        if jp.exists() and not jp.is_file():
            raise ValidationError("--json", f"{jp} exists and is not a regular file")
        if jp.is_file() and not _is_results_json(jp):
            raise ValidationError("--json", f"{jp} exists and is not a masv results.json; refusing to replace a "
                                            "file masv did not write (move it away or choose another name)")
        _check_creatable(jp, "--json")
        if out_dir is not None:
            o = Path(out_dir).absolute().resolve()
            j = jp.absolute().resolve()
            if o == j or o in j.parents:
                raise ValidationError("--json", f"{jp} is inside the report directory {out_dir}, which has its "
                                                "own results.json; choose a file outside it")
    return mode


# --------------------------------------------------------------------------- test hook, cleanup

def _stage(name: str) -> None:
    if os.environ.get("MASV_TEST_STOP_AT") != name:
        return
    how = os.environ.get("MASV_TEST_STOP_SIGNAL", "KILL").upper()
    if how == "SLEEP":
        time.sleep(float(os.environ.get("MASV_TEST_SLEEP", "30")))
        return
    os.kill(os.getpid(), getattr(signal, "SIG" + how))
    time.sleep(5)                                    # the signal arrives during this sleep


def cleanup_temporaries() -> None:
    """Remove this process's publishing temporaries (for signal handlers that do not raise).

    Only the temporary build directories are removed; in the fallback publication, an old report
    set aside is renamed back when its directory is missing."""
    for p in sorted(_ACTIVE, key=str):
        _discard(p)
    _ACTIVE.clear()


def _discard(p: Path) -> None:
    if p.name.startswith(".") and ".masv-old." in p.name:
        out = p.parent / p.name[1:].split(".masv-old.")[0]
        if not os.path.lexists(out) and p.is_dir():
            os.rename(p, out)                      # put the old report back
            return
    shutil.rmtree(p, ignore_errors=True)


def _remove_stale(out: Path) -> None:
    """Remove what dead runs left beside ``out`` (call with the lock held: no live run owns them).

    An old report set aside by a fallback run killed between its two renames is renamed back when
    ``out`` is missing.  Also the temporaries of the previous version (``.<name>.*.tmp``,
    ``.<name>.old-*``)."""
    parent = out.parent
    try:
        names = sorted(os.listdir(parent))
    except OSError:
        return
    legacy = f".{out.name}."
    old = [n for n in names if n.startswith(_old_prefix(out)) or n.startswith(legacy + "old-")]
    old = [n for n in old if (parent / n).is_dir() and not (parent / n).is_symlink()]
    if old and not os.path.lexists(out):
        newest = max(old, key=lambda n: (parent / n).stat().st_mtime)
        os.rename(parent / newest, out)         # the only copy of the old report: put it back
    if _legacy_lock(parent / f".{out.name}.masv-lock"):
        with contextlib.suppress(OSError):
            os.unlink(parent / f".{out.name}.masv-lock")
    for n in os.listdir(parent):
        p = parent / n
        if not p.is_dir() or p.is_symlink():
            continue
        if (n.startswith(_tmp_prefix(out)) or n.startswith(_old_prefix(out))
                or (n.startswith(legacy) and (n.endswith(".tmp") or n[len(legacy):].startswith("old-")))):
            shutil.rmtree(p, ignore_errors=True)


def _open_lock(target: Path) -> int:
    try:
        return os.open(target, os.O_RDONLY | os.O_DIRECTORY)
    except OSError:
        import hashlib
        d = lock_fallback_dir()
        d.mkdir(mode=0o700, exist_ok=True)
        key = hashlib.sha256(os.fsencode(str(target.resolve()))).hexdigest()[:32]
        return os.open(d / f"{key}.lock", os.O_RDWR | os.O_CREAT, 0o600)


@contextlib.contextmanager
def _locked(out: Path, mode: str, progress):
    target = lock_target(out, mode)
    fd = _open_lock(target)
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            if progress:
                progress(f"masv: another run is writing {out if mode == 'merge' else f'into {target}'}; "
                         "waiting for it to finish")
            fcntl.flock(fd, fcntl.LOCK_EX)
        yield
    finally:
        os.close(fd)                                # releases the lock


@contextlib.contextmanager
def _temporary(path: Path):
    """Register ``path`` as a temporary; remove it on any exception (KeyboardInterrupt included)."""
    _ACTIVE.add(path)
    try:
        yield path
    except BaseException:
        _discard(path)
        raise
    finally:
        _ACTIVE.discard(path)


# --------------------------------------------------------------------------- atomic exchange

_AT_FDCWD = -100
_RENAME_EXCHANGE = 2


def exchange(a, b) -> bool:
    """Swap the directory entries ``a`` and ``b`` atomically (``renameat2(RENAME_EXCHANGE)``).

    Returns False when the system or file system cannot (then nothing happened); raises OSError
    for other failures."""
    if os.environ.get("MASV_TEST_NO_EXCHANGE") == "1":
        return False
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        fn = libc.renameat2
    except (OSError, AttributeError):
        return False
    fn.argtypes = [ctypes.c_int, ctypes.c_char_p, ctypes.c_int, ctypes.c_char_p, ctypes.c_uint]
    fn.restype = ctypes.c_int
    if fn(_AT_FDCWD, os.fsencode(str(a)), _AT_FDCWD, os.fsencode(str(b)), _RENAME_EXCHANGE) == 0:
        return True
    e = ctypes.get_errno()
    if e in (errno.ENOSYS, errno.EINVAL, errno.ENOTSUP, errno.EOPNOTSUPP):
        return False
    raise OSError(e, os.strerror(e), str(b))


def _fsync_dir(d: Path) -> None:
    with contextlib.suppress(OSError):
        fd = os.open(d, os.O_RDONLY)
        try:
            os.fsync(fd)
        finally:
            os.close(fd)


# --------------------------------------------------------------------------- writing

def _marker_text(doc: dict, files, owns: bool, kind: str = "verify") -> str:
    return json.dumps({"tool": TOOL, "schema": SCHEMA_NAME, "version": SCHEMA_VERSION, "kind": kind,
                       "created": doc["created"], "owns_directory": owns, "files": sorted(files)}, indent=2) + "\n"


def _write_tree(root: Path, contents: dict[str, bytes]) -> None:
    for rel, data in contents.items():
        dest = root / rel
        dest.parent.mkdir(parents=True, exist_ok=True)
        dest.write_bytes(data)


def _publish_new(out: Path, contents: dict[str, bytes], figure_rels: list[str], doc: dict) -> None:
    def build(tmp: Path) -> None:
        figs = {r: contents[r] for r in figure_rels}
        _write_tree(tmp, figs)
        _stage("figures-written")
        _write_tree(tmp, {r: d for r, d in contents.items() if r not in figs})
        _stage("files-written")

    _publish_built(out, build, lambda files: _marker_text(doc, files, True))


def _publish_built(out: Path, build, marker) -> None:
    """Build the new directory with ``build(tmp)`` in a temporary sibling, add the marker
    ``marker(files)`` and publish it in one atomic step (module docstring)."""
    parent = out.parent
    tmp = parent / f"{_tmp_prefix(out)}{os.getpid()}.{secrets.token_hex(4)}"
    with _temporary(tmp):
        tmp.mkdir()
        _stage("temp-created")
        build(tmp)
        (tmp / MARKER).write_text(marker(_tree(tmp)[0]), encoding="utf-8")
        os.chmod(tmp, 0o755)
        _stage("marker-written")
        if os.path.lexists(out):
            if exchange(tmp, out):
                _fsync_dir(parent)
                _stage("exchanged")
            else:
                aside = parent / f"{_old_prefix(out)}{os.getpid()}.{secrets.token_hex(4)}"
                with _temporary(aside):
                    os.rename(out, aside)
                    _stage("old-moved-aside")
                    os.rename(tmp, out)
                    _fsync_dir(parent)
                    _stage("exchanged")
                    shutil.rmtree(aside)
        else:
            os.rename(tmp, out)
            _fsync_dir(parent)
            _stage("exchanged")
        shutil.rmtree(tmp, ignore_errors=True)     # now the old report (or nothing)
    _stage("old-removed")


def _check_merge(out: Path, contents: dict[str, bytes]) -> set[str]:
    """The files of ``out`` the tool wrote; refuse when the report would overwrite any other."""
    marker = _read_marker(out)
    ours = set(marker["files"]) if marker else set()
    for rel in contents:
        p = out / rel
        if os.path.lexists(p) and rel not in ours:
            raise ValidationError("--out", f"{p} exists and was not written by masv; --force never overwrites "
                                           "a file it did not write: move it away or choose another --out")
        for q in list(Path(rel).parents)[:-1]:
            if (out / q).exists() and not (out / q).is_dir():
                raise ValidationError("--out", f"{out / q} is a file where the report needs a folder")
    return ours


def _merge(out: Path, contents: dict[str, bytes], doc: dict, kind: str = "verify") -> None:
    ours = _check_merge(out, contents)
    for rel in list(contents) + [MARKER]:            # temporaries of killed merging runs
        p = out / rel
        with contextlib.suppress(OSError):
            for q in p.parent.glob(f".{p.name}.*.tmp"):
                if q.is_file() and not q.is_symlink():
                    q.unlink()
    for rel, data in contents.items():
        atomic_write_bytes(out / rel, data)
    if MERGE_LOCK in ours and _legacy_lock(out / MERGE_LOCK):     # an earlier version's lock file
        with contextlib.suppress(OSError):
            os.unlink(out / MERGE_LOCK)
        ours.discard(MERGE_LOCK)
    atomic_write_text(out / MARKER, _marker_text(doc, ours | set(contents), False, kind))


def write_report(results: list[CaseResult], out_dir, *, command: str, settings: dict, json_path=None,
                 force: bool = False, progress=None, page=None) -> Path:
    """Write the report into ``out_dir`` (rules in the module docstring) and ``json_path``.

    Writes ``results.json``, ``report.html`` (self-contained: figures embedded), ``report.txt``,
    every figure as ``<case>/<figure>.png`` (the same PNG bytes the page embeds) and the marker
    ``.masv-report``.  Figures and the page are rendered before anything is written: a figure that
    fails to render leaves every file as it was.

    Parameters
    ----------
    results : list of CaseResult
    out_dir : path
    command, settings
        Recorded in the JSON (``results_to_json``).
    json_path : path, optional
        Also write the same JSON there, after the report is published.
    force : bool
        Merge into a directory this tool did not write (never deleting or overwriting its files).
    progress : callable(str), optional
        Told when the run waits for another run's lock.
    page : verification.report.html_report.Page, optional
        The page's title and verdict (default: a verification report with the checks' verdict).

    Returns
    -------
    Path
        ``out_dir``.

    Raises
    ------
    ValidationError
        ``--out``: refused directory (see ``inspect_out``); ``--json``: the JSON file could not be
        written (the report in ``out_dir`` is complete).
    """
    out = Path(out_dir).absolute()
    preflight(out, json_path, force)
    doc = results_to_json(results, command=command, settings=settings)
    text = document_text(doc)
    figures = render_figures(results)
    contents: dict[str, bytes] = {}
    for case_figs in figures:
        for f in case_figs:
            contents[f.rel] = f.png
    figure_rels = list(contents)
    contents["results.json"] = text.encode("utf-8")
    contents["report.txt"] = text_report(results, doc, page).encode("utf-8")
    contents["report.html"] = render_html(results, doc, figures, page).encode("utf-8")

    out.parent.mkdir(parents=True, exist_ok=True)
    lock_mode = "merge" if inspect_out(out, force) == "merge" else "replace"
    if lock_mode == "merge":
        _check_merge(out, contents)                  # refuse before creating even the lock file
    with _locked(out, lock_mode, progress):
        _stage("locked")
        mode = inspect_out(out, force)               # again: another run may have written it meanwhile
        if (mode == "merge") != (lock_mode == "merge"):
            raise ValidationError("--out", f"{out_dir} changed while this run was waiting to write it; run again")
        if mode == "merge":
            _merge(out, contents, doc)
        else:
            _remove_stale(out)
            _publish_new(out, contents, figure_rels, doc)
        if json_path is not None:
            try:
                atomic_write_text(json_path, text)
            except OSError as exc:
                raise ValidationError("--json", f"cannot write {json_path} ({exc.strerror or exc}); the report "
                                                f"in {out_dir} is complete") from exc
            _stage("json-written")
    return Path(out_dir)


def publish_tree(out_dir, build, *, kind: str, force: bool = False, progress=None) -> Path:
    """Write the files that ``build(folder)`` creates into ``out_dir`` by the rules of the report
    directory (module docstring): a new directory, or one masv wrote, is replaced in one atomic
    step; with ``force``, a directory of the user's gets the files added (never overwriting one it
    did not write).  ``kind`` names the command in the marker.  Call :func:`preflight` on
    ``out_dir`` before the work; this checks again, under the lock, before anything is written."""
    import datetime
    import tempfile

    out = Path(out_dir).absolute()
    preflight(out, None, force)
    doc = {"created": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds")}
    out.parent.mkdir(parents=True, exist_ok=True)
    lock_mode = "merge" if inspect_out(out, force) == "merge" else "replace"
    with _locked(out, lock_mode, progress):
        mode = inspect_out(out, force)
        if (mode == "merge") != (lock_mode == "merge"):
            raise ValidationError("--out", f"{out_dir} changed while this run was waiting to write it; run again")
        if mode != "merge":
            _remove_stale(out)
            _publish_built(out, build, lambda files: _marker_text(doc, files, True, kind))
            return Path(out_dir)
        with tempfile.TemporaryDirectory(prefix="masv-") as staging:
            build(Path(staging))
            contents = {rel: (Path(staging) / rel).read_bytes() for rel in sorted(_tree(Path(staging))[0])}
            _merge(out, contents, doc, kind)
    return Path(out_dir)
