"""V11: pendulum / load-resonance (and piston antiresonance) frequencies against stored baselines.

Baselines live in ``verification/baselines/<case>.json`` (format ``masv-baseline`` version 1), one
entry for the default settings and one for ``--quick`` (coarse meshes give other numbers).  They
are regression anchors: ``masv baseline update`` rewrites them from a run, ``masv baseline check``
compares.  A case without a stored baseline gets no V11 checks and a note saying so.
"""
from __future__ import annotations

import datetime as _dt
import json
from pathlib import Path

from masv.files import atomic_write_text
from masv.validation import ValidationError

from . import tolerances as tol
from .checks import relative_check

BASELINE_DIR = Path(__file__).resolve().parent / "baselines"
FORMAT = "masv-baseline"
VERSION = 1
QUANTITIES = {"pendulum_hz": "pendulum mode", "load_resonance_hz": "load-resonance mode",
              "antiresonance_hz": "piston antiresonance"}


def baseline_path(case: str, directory: Path | None = None) -> Path:
    return (directory or BASELINE_DIR) / f"{case}.json"


def load_baseline(case: str, directory: Path | None = None) -> dict | None:
    p = baseline_path(case, directory)
    if not p.is_file():
        return None
    try:
        data = json.loads(p.read_text(encoding="utf-8"))
    except json.JSONDecodeError as exc:
        raise ValidationError(str(p), f"malformed baseline JSON ({exc})") from exc
    if data.get("format") != FORMAT or data.get("version") != VERSION:
        raise ValidationError(f"{p}:format", f"expected {FORMAT!r} version {VERSION}")
    return data


def _key(quick: bool) -> str:
    return "quick" if quick else "default"


def baseline_checks(case: str, quick: bool, values: dict, directory: Path | None = None) -> list:
    """V11 checks of ``values`` (lists of Hz by quantity) against the stored baseline."""
    data = load_baseline(case, directory)
    entry = (data or {}).get("entries", {}).get(_key(quick))
    if entry is None:
        return []
    out = []
    for q, label in QUANTITIES.items():
        if q not in values or q not in entry:
            continue
        ref, new = entry[q], values[q]
        labels = entry.get("actuators") if q == "antiresonance_hz" else None
        if len(ref) != len(new):
            out.append(relative_check("V11", f"number of {label} frequencies", "1", len(ref), "baseline",
                                      len(new), "this run", 0.0))
            continue
        for k, (r, v) in enumerate(zip(ref, new)):
            name = f"{label} {labels[k]}" if labels else f"{label} {k + 1}"
            out.append(relative_check("V11", f"{name} frequency", "Hz", r, f"baseline ({entry.get('created', '?')})",
                                      v, "this run", tol.V11_REL))
    return out


def has_baseline(case: str, quick: bool, directory: Path | None = None) -> bool:
    data = load_baseline(case, directory)
    return bool(data and _key(quick) in data.get("entries", {}))


def update_baseline(case: str, quick: bool, values: dict, directory: Path | None = None) -> Path:
    """Store ``values`` as the baseline of ``case`` (atomic write; the other entry is kept)."""
    p = baseline_path(case, directory)
    data = load_baseline(case, directory) or {"format": FORMAT, "version": VERSION, "case": case, "entries": {}}
    entry = {k: v for k, v in values.items()}
    entry["created"] = _dt.datetime.now(_dt.timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ")
    data["entries"][_key(quick)] = entry
    atomic_write_text(p, json.dumps(data, indent=2) + "\n")
    return p
