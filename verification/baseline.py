"""V11: pendulum / load-resonance (and piston antiresonance) frequencies against stored baselines.

A baseline is found by **what the user wrote**, not by the case name and not by values the code
derives: the key is the SHA-256 of the canonical JSON (sorted keys, no blanks, every number
written as a float with ``repr``, ``-0.0`` as ``0.0``) of :func:`key_document`:

- FEM cases: the hardware as written (the shipped configuration's TOML for ``hardware = "name"``,
  the file's for ``{file = ...}``, the ``[hardware]`` table itself; an imported structure by the
  content hash of its model instead of its path), without names and descriptions, and of the
  ``[analysis]`` table (with ``[quick]``'s overrides for ``--quick``) the keys the V11 values depend
  on, as written: ``maxh``, ``fem_modes``, ``cutoff_hz``, ``residual``, ``damping``,
  ``condensation``, ``damped_static_modes``, ``gimbal_residual`` (:data:`KEY_SETTINGS`); and the
  settings label.
- Simplex cases: the ``[simplex]`` table as written; quick and default share one baseline.

So ``preset = "rs25"`` is keyed as the text it is, not as the preset's parameters: a change of a
preset, a default or a code path that moves the values of a shipped case finds the same
baseline and FAILS V11, until ``masv baseline update --reason TEXT`` stores the new values with
the reason (and the values they replace).  Writing out a value equal to a default or a preset's
(``K_ac = 1.2e8`` as an override) is a different input, with a key of its own: it keeps its value
when the preset changes.  Left out, as they do not enter V11: the case and hardware names and
descriptions, the Exudyn settings ``cb_modes``/``static_modes`` and the V8-V10 settings.

An embedded case (a file of ``verification/cases``) without its stored baseline is a failing V11
check, never a finding; any other case without one gets a finding saying how to store one.

Files (format ``masv-baseline`` version 3) live in ``verification/baselines/`` (the embedded
cases) or in a directory given with ``masv baseline update --into DIR`` and
``masv verify --baselines DIR``; each holds one entry, its full key, the key document, the reason
it was stored and what it replaced, so a reviewer sees what it is for; a hand-edited file whose
content no longer matches its key is refused.  ``masv baseline rekey`` rewrites stored files under
the current key definition with their values unchanged.
"""
from __future__ import annotations

import contextlib
import dataclasses
import datetime as _dt
import hashlib
import json
import math
import re
from pathlib import Path

import numpy as np

from masv.files import atomic_write_text
from masv.validation import ValidationError

from . import tolerances as tol
from .checks import flag_check, relative_check

BASELINE_DIR = Path(__file__).resolve().parent / "baselines"
FORMAT = "masv-baseline"
VERSION = 3
#: Earlier file versions ``rekey`` reads (version 2: keyed by the parsed hardware, presets expanded).
REKEY_VERSIONS = (1, 2, 3)
QUANTITIES = {"pendulum_hz": "pendulum mode", "load_resonance_hz": "load-resonance mode",
              "antiresonance_hz": "piston antiresonance"}
#: The analysis settings that determine the V11 values of a FEM case (module docstring).
KEY_SETTINGS = ("maxh", "fem_modes", "cutoff_hz", "residual", "damping", "condensation", "damped_static_modes",
                "gimbal_residual")


# -- the key ---------------------------------------------------------------------------------

def _canon(v):
    """Plain JSON values: every number a float (``-0.0`` -> ``0.0``), arrays and tuples lists,
    dataclasses dicts of their fields."""
    if v is None or isinstance(v, (bool, str)):
        return v
    if isinstance(v, (int, float, np.integer, np.floating)):
        return float(v) + 0.0
    if isinstance(v, np.ndarray):
        return _canon(v.tolist())
    if isinstance(v, (list, tuple)):
        return [_canon(x) for x in v]
    if isinstance(v, dict):
        return {str(k): _canon(x) for k, x in v.items()}
    if dataclasses.is_dataclass(v):
        return {f.name: _canon(getattr(v, f.name)) for f in dataclasses.fields(v)}
    if isinstance(v, (_dt.date, _dt.time)):          # a TOML date or time, as written
        return v.isoformat()
    raise TypeError(f"cannot canonicalise {type(v).__name__}")


def _written_hardware(case) -> dict:
    """The hardware of a FEM case as written (module docstring)."""
    from fem_models.configs import config_path
    from masv.files import read_toml

    value = case.written.get("hardware")
    if isinstance(value, str):
        hw = read_toml(config_path(value))
    elif isinstance(value, dict) and set(value) == {"file"}:
        f = Path(value["file"])
        base = Path(case.source).parent if case.source else Path.cwd()
        hw = read_toml(f if f.is_absolute() else base / f)
    else:
        hw = dict(value or {})
    hw = {k: v for k, v in hw.items() if k not in ("name", "description")}
    s = case.hardware.structure
    if s is not None and s.imported:                  # the model's content, wherever the file lies
        from fem_models.io.assemble import imported_content_sha256
        hw["structure"] = dict({k: v for k, v in hw.get("structure", {}).items() if k != "file"},
                               imported_sha256=imported_content_sha256(s.file))
    return hw


def key_document(case, quick: bool) -> dict:
    """What the baseline of ``case`` with these settings is keyed by: the input as written
    (module docstring)."""
    if not case.written:
        raise ValueError(f"case {case.name!r} carries no written input (build it with case_from_dict)")
    if case.kind == "simplex":
        return {"kind": "simplex", "simplex": _canon(case.written.get("simplex", {}))}
    analysis = {k: v for k, v in case.written.get("analysis", {}).items() if k in KEY_SETTINGS}
    if quick:
        analysis.update({k: v for k, v in case.written.get("quick", {}).items() if k in KEY_SETTINGS})
    return {"kind": "fem", "settings": _label(case, quick), "hardware": _canon(_written_hardware(case)),
            "analysis": _canon(analysis)}


def is_embedded(case) -> bool:
    """Whether ``case`` was read from a file of the package's ``verification/cases``."""
    from .cases import CASE_DIR
    return bool(case.source) and Path(case.source).resolve().parent == CASE_DIR


def canonical_json(doc) -> str:
    return json.dumps(doc, sort_keys=True, separators=(",", ":"), ensure_ascii=True, allow_nan=False)


def baseline_key(case, quick: bool) -> str:
    """SHA-256 (hex) of the canonical JSON of :func:`key_document`."""
    return hashlib.sha256(canonical_json(key_document(case, quick)).encode("ascii")).hexdigest()


def _label(case, quick: bool) -> str:
    return "default" if case.kind == "simplex" or not quick else "quick"


# -- files -------------------------------------------------------------------------------------

def baseline_filename(case, quick: bool, key: str | None = None) -> str:
    """``<case>--<default|quick>--<first 16 hex digits of the key>.json`` (the name is for people;
    the lookup uses the key)."""
    key = key or baseline_key(case, quick)
    name = re.sub(r"[^A-Za-z0-9_.-]", "_", case.name) or "case"
    return f"{name}--{_label(case, quick)}--{key[:16]}.json"


def load_baseline_file(path) -> dict:
    """A version-2 baseline file, checked: format, version, the entry, and that its key is the
    hash of its key document."""
    p = Path(path)
    try:
        data = json.loads(p.read_text(encoding="utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise ValidationError(str(p), f"malformed baseline JSON ({exc})") from exc
    except OSError as exc:
        raise ValidationError(str(p), f"cannot read baseline file ({exc.strerror})") from exc
    if not isinstance(data, dict) or data.get("format") != FORMAT or data.get("version") != VERSION:
        raise ValidationError(f"{p}:format", f"expected {FORMAT!r} version {VERSION}")
    for k, t in (("key", str), ("key_document", dict), ("values", dict)):
        if not isinstance(data.get(k), t):
            raise ValidationError(f"{p}:{k}", f"expected a {t.__name__}")
    digest = hashlib.sha256(canonical_json(data["key_document"]).encode("ascii")).hexdigest()
    if digest != data["key"]:
        raise ValidationError(f"{p}:key", "the key is not the hash of the file's key_document (edited by hand?)")
    return data


def _directories(directories) -> list[Path]:
    return [Path(d) for d in (directories or ())] + [BASELINE_DIR]


def find_baseline(case, quick: bool, directories=()) -> tuple[dict, Path] | None:
    """The stored baseline of ``case`` with these settings: searched in ``directories`` first,
    then in the package's ``baselines/``; None when there is none."""
    key = baseline_key(case, quick)
    for d in _directories(directories):
        for p in sorted(d.glob(f"*--{key[:16]}.json")):
            data = load_baseline_file(p)
            if data["key"] == key:
                return data, p
    return None


def baseline_checks(entry: dict, values: dict, created: str = "?") -> list:
    """V11 checks of ``values`` (lists of Hz by quantity) against a stored entry."""
    out = []
    for q, label in QUANTITIES.items():
        if q not in values or q not in entry:
            continue
        ref, new = entry[q], values[q]
        if q == "antiresonance_hz":
            out.extend(_by_actuator(label, entry, values, created))
            continue
        if len(ref) != len(new):
            out.append(relative_check("V11", f"number of {label} frequencies", "1", len(ref), "baseline",
                                      len(new), "this run", 0.0))
            continue
        for k, (r, v) in enumerate(zip(ref, new)):
            name = f"{label} {k + 1}"
            out.append(relative_check("V11", f"{name} frequency", "Hz", r, f"baseline ({created})",
                                      v, "this run", tol.V11_REL))
    return out


def _by_actuator(label: str, entry: dict, values: dict, created: str) -> list:
    """Per-actuator values compared by actuator NAME, never by list position: the stored
    ``actuators`` and this run's name the entries; a name in one and not the other fails."""
    q = "antiresonance_hz"
    names_ref, names_new = entry.get("actuators"), values.get("actuators")
    if names_ref is None or names_new is None or len(names_ref) != len(entry[q]) or len(names_new) != len(values[q]):
        return [relative_check("V11", f"{label} frequencies named by actuator (stored 'actuators')", "1",
                               len(entry[q]), "baseline", math.nan, "this run", 0.0)]
    ref = dict(zip(names_ref, entry[q]))
    new = dict(zip(names_new, values[q]))
    out = []
    for name in names_new:
        if name not in ref:
            out.append(relative_check("V11", f"{label} {name}: in the baseline", "1", math.nan, "baseline",
                                      1.0, "this run", 0.0, signals=(name,)))
            continue
        out.append(relative_check("V11", f"{label} {name} frequency", "Hz", ref[name], f"baseline ({created})",
                                  new[name], "this run", tol.V11_REL, signals=(name,)))
    for name in names_ref:
        if name not in new:
            out.append(relative_check("V11", f"{label} {name}: in this run", "1", 1.0, "baseline",
                                      math.nan, "this run", 0.0, signals=(name,)))
    return out


def v11(case, quick: bool, values: dict, directories=()) -> tuple[list, str | None]:
    """(V11 checks, None) when a baseline is stored for this input; for an embedded case without
    one a failing check, for any other case ([], finding text)."""
    found = find_baseline(case, quick, directories)
    if found is None:
        where = ", ".join(str(d) for d in _directories(directories))
        key = baseline_key(case, quick)[:16]
        if is_embedded(case):
            return [flag_check("V11", f"stored baseline of the embedded case ({_label(case, quick)} settings)", False,
                               "verification/baselines", "this run",
                               note=f"no stored baseline has key {key} (searched {where}): the case file changed "
                                    "without `masv baseline update --case NAME --reason TEXT`")], None
        return [], (f"no baseline for case {case.name!r} ({_label(case, quick)} settings): no stored baseline has this "
                    f"input as written and these settings (key {key}, searched {where}); V11 not "
                    "checked; `masv baseline update --config FILE --into DIR --reason TEXT` stores one")
    data, p = found
    return baseline_checks(data["values"], values, data.get("created", "?")), None


def store_baseline(case, quick: bool, values: dict, directory=None, *, created: str | None = None,
                   reason: str = "", previous: dict | None = None) -> Path:
    """Store ``values`` as the baseline of this input (atomic write) in ``directory`` (default:
    the package's ``baselines/``) with the ``reason``; an older file with the same key is replaced
    and its values, date and reason are kept in the new file's ``previous`` (unless given)."""
    d = Path(directory) if directory is not None else BASELINE_DIR
    d.mkdir(parents=True, exist_ok=True)
    doc = key_document(case, quick)
    key = hashlib.sha256(canonical_json(doc).encode("ascii")).hexdigest()
    olds = sorted(d.glob(f"*--{key[:16]}.json"))
    if previous is None:
        for old in olds:
            with contextlib.suppress(ValidationError):
                o = load_baseline_file(old)
                if o["key"] == key:
                    previous = {k: o.get(k) for k in ("values", "created", "reason")}
    data = {"format": FORMAT, "version": VERSION, "key": key, "case": case.name, "settings": _label(case, quick),
            "created": created or _dt.datetime.now(_dt.timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ"),
            "reason": str(reason), "values": dict(values), "key_document": doc}
    if previous:
        data["previous"] = previous
    p = d / baseline_filename(case, quick, key)
    for old in olds:
        if old != p:
            old.unlink()
    atomic_write_text(p, json.dumps(data, indent=2) + "\n")
    return p


def rekey(cases, directory=None) -> list[Path]:
    """Re-key the stored baselines of ``cases`` (default and quick) after a change of the key
    definition, keeping their values: each file is matched by its case name and settings label
    (``case``, ``settings`` fields; version-1 files ``<case>.json`` by their entries) and written
    again under the current key.  Returns the files written."""
    d = Path(directory) if directory is not None else BASELINE_DIR
    written = []
    for case in cases:
        labels = ("default",) if case.kind == "simplex" else ("default", "quick")
        for label in labels:
            entry = created = None
            old_files = []
            v1 = d / f"{case.name}.json"
            if v1.is_file():
                data = json.loads(v1.read_text(encoding="utf-8"))
                if data.get("version") == 1 and label in data.get("entries", {}):
                    entry = dict(data["entries"][label])
                    created = entry.pop("created", None)
            reason, previous = "", None
            for p in sorted(d.glob("*--*--*.json")):
                data = json.loads(p.read_text(encoding="utf-8"))
                if (data.get("case") == case.name and data.get("settings") == label
                        and data.get("version") in REKEY_VERSIONS):
                    entry, created = data["values"], data.get("created")
                    reason, previous = data.get("reason", ""), data.get("previous")
                    old_files.append(p)
            if entry is None:
                continue
            q = label == "quick"
            new = store_baseline(case, q, entry, d, created=created, reason=reason, previous=previous or {})
            for p in old_files:
                if p != new and p.exists():
                    p.unlink()
            written.append(new)
    return written
