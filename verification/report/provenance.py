"""Where a result comes from: package versions, project version, source revision.

Versions are read with ``importlib.metadata`` (the heavy packages are never imported just for a
version).  Everything here is the same for two runs of the same installation and source tree, so
``results.json`` stays byte-identical apart from ``created`` and the timings.
"""
from __future__ import annotations

import importlib.metadata as _md
import platform
import subprocess
import sys
import tomllib
from pathlib import Path

PROJECT = "masv-xverify"

#: Distributions whose versions go into every report (slycot only when installed).
PACKAGES = ("numpy", "scipy", "control", "exudyn", "pin", "ngsolve", "trimesh", "matplotlib", "jinja2",
            "jsonschema", "slycot")
_OPTIONAL = ("slycot",)

_SOURCE_ROOT = Path(__file__).resolve().parents[2]


def package_versions() -> dict[str, str]:
    """Distribution name -> version ("not installed" for a required one that is missing)."""
    out = {}
    for name in PACKAGES:
        try:
            out[name] = _md.version(name)
        except _md.PackageNotFoundError:
            if name not in _OPTIONAL:
                out[name] = "not installed"
    return out


def project_version(root: Path = _SOURCE_ROOT) -> str:
    """The installed project's version, else the ``pyproject.toml`` of the source tree, else "unknown"."""
    pp = root / "pyproject.toml"
    if pp.is_file():
        try:
            proj = tomllib.loads(pp.read_text(encoding="utf-8")).get("project", {})
            if proj.get("name") == PROJECT and isinstance(proj.get("version"), str):
                return proj["version"]
        except (OSError, tomllib.TOMLDecodeError, UnicodeDecodeError):
            pass
    try:
        return _md.version(PROJECT)
    except _md.PackageNotFoundError:
        return "unknown"


def _git(root: Path, *args: str) -> str | None:
    try:
        r = subprocess.run(["git", "-C", str(root), *args], capture_output=True, text=True, timeout=20,
                           stdin=subprocess.DEVNULL)
    except (OSError, subprocess.SubprocessError):
        return None
    return r.stdout if r.returncode == 0 else None


def source_revision(root: Path = _SOURCE_ROOT) -> tuple[str, bool | None]:
    """(commit, dirty) of the source tree when it is a git checkout, else ("unknown", None).

    ``dirty`` is whether tracked files differ from the commit (untracked files, such as reports
    written into the tree, do not count)."""
    top = _git(root, "rev-parse", "--show-toplevel")
    if top is None or Path(top.strip()).resolve() != root:
        return "unknown", None
    head = _git(root, "rev-parse", "HEAD")
    if head is None:
        return "unknown", None
    status = _git(root, "status", "--porcelain", "--untracked-files=no")
    return head.strip(), (None if status is None else bool(status.strip()))


def run_provenance() -> dict:
    """The run-wide provenance block of results.json (schema v2 ``provenance``)."""
    rev, dirty = source_revision()
    return {
        "project": PROJECT,
        "project_version": project_version(),
        "source_revision": rev,
        "source_dirty": dirty,
        "python": platform.python_version(),
        "platform": f"{platform.system()} {platform.release()} {platform.machine()}",
        "packages": package_versions(),
        "python_implementation": sys.implementation.name,
    }
