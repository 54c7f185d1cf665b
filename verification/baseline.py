"""V11: pendulum / load-resonance (and piston antiresonance) frequencies against stored baselines.

A baseline is found by the **content** that determines its values, not by the case name,
so an edited copy of a case that keeps its name has no baseline until one is stored
for it, and an unchanged copy under another name finds the embedded one.

The key is the SHA-256 of the canonical JSON (sorted keys, no blanks, every number written as a
float with ``repr``, ``-0.0`` as ``0.0``) of :func:`key_document`:

- FEM cases: the parsed hardware (:func:`canonical_hardware`: gravity, structure generator, patch
  model, material and parameters; every engine's gimbal, axes, thrust, thrust direction, gimbal
  stiffness and damping, nozzle geometry or mass properties; every actuator's name, engine,
  attach points and parameters, in file order) and the analysis settings the V11 values depend
  on: the effective mesh size ``maxh`` (the ``[analysis]``/``[quick]`` override, else the
  structure's), ``fem_modes`` (which modes exist), ``cutoff_hz`` and ``residual`` (the MASV
  partition that gives the pendulum and load-resonance frequencies) and ``damping`` (the
  structural damping of SPEC 4.4, model, ratio and reference: it moves the piston antiresonance),
  the effective static ``condensation`` (:func:`verification.cases.condensation_of`: ``"loaded"``
  or ``"paper"``, so a case that leaves it to the default and one that names the same form share
  a baseline) and ``damped_static_modes`` (the Kelvin-Voigt static modes, ``masv.model``); both
  move the V11 values.  Left out: the case and hardware names and descriptions (no
  physics), the Exudyn settings ``cb_modes``/``static_modes`` and the V8-V10 settings (V11
  compares MASV only), and the preset name of an actuator (its parameters are hashed).
- Simplex cases: the actuator parameters and the rigid load (``J_n``, ``R``, ``K_L``, ``K_n``,
  ``D_n``); ``--quick`` changes nothing there, so quick and default share one baseline.

Files (format ``masv-baseline`` version 2) live in ``verification/baselines/`` (the embedded
cases) or in a directory given with ``masv baseline update --into DIR`` and
``masv verify --baselines DIR``; each holds one entry, its full key and the key document, so a
reviewer sees what it is for and a hand-edited file whose content no longer matches its key is
refused.  A case without a stored baseline gets no V11 checks and a finding saying so.
"""
from __future__ import annotations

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
from .checks import relative_check

BASELINE_DIR = Path(__file__).resolve().parent / "baselines"
FORMAT = "masv-baseline"
VERSION = 2
QUANTITIES = {"pendulum_hz": "pendulum mode", "load_resonance_hz": "load-resonance mode",
              "antiresonance_hz": "piston antiresonance"}
#: The analysis settings that determine the V11 values of a FEM case (module docstring).
KEY_SETTINGS = ("maxh", "fem_modes", "cutoff_hz", "residual", "damping", "condensation", "damped_static_modes")
_ENGINE_FIELDS = ("name", "gimbal", "pitch_axis", "yaw_axis", "thrust", "thrust_direction", "K_n", "D_n")
_ACTUATOR_FIELDS = ("name", "engine", "structure_point", "engine_point")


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
    raise TypeError(f"cannot canonicalise {type(v).__name__}")


def canonical_hardware(hw) -> dict:
    """The physics of a parsed ``Hardware`` as plain JSON values (names and descriptions of the
    hardware left out; engine and actuator names kept: the baseline values are per actuator)."""
    engines = []
    for e in hw.engines:
        d = {k: _canon(getattr(e, k)) for k in _ENGINE_FIELDS}
        # an engine given by its nozzle is determined by the nozzle (its mass properties follow)
        if e.nozzle is not None:
            d["nozzle"] = _canon(e.nozzle)
        else:
            d["mass_properties"] = _canon(e.mass_properties)
        engines.append(d)
    actuators = [dict({k: _canon(getattr(a, k)) for k in _ACTUATOR_FIELDS}, params=_canon(a.params))
                 for a in hw.actuators]
    s = hw.structure
    if s is not None and s.imported:                  # the model's content, wherever the file lies
        from fem_models.io.assemble import imported_content_sha256
        structure = {"imported_sha256": imported_content_sha256(s.file), "patch_model": s.patch_model}
    else:
        structure = None if s is None else {"generator": s.generator, "maxh": _canon(s.maxh), "patch_model": s.patch_model,
                                            "material": _canon(s.material), "params": _canon(dict(s.params))}
    if s is not None and s.boundary != "clamped":     # only when not the default: clamped keys unchanged
        structure["boundary"] = s.boundary
        structure["payload"] = None if s.payload is None else _canon(s.payload)
    return {"gravity": _canon(hw.gravity), "structure": structure, "engines": engines, "actuators": actuators}


def key_document(case, quick: bool) -> dict:
    """What the baseline of ``case`` with these settings depends on (module docstring)."""
    if case.kind == "simplex":
        act, load = case.simplex
        return {"kind": "simplex", "actuator": _canon(act), "load": _canon(load)}
    st = case.settings(quick)
    hw = canonical_hardware(case.hardware)
    maxh = st.maxh if st.maxh is not None else case.hardware.structure.maxh
    hw["structure"].pop("maxh", None)       # the effective mesh size is in the settings
    from .cases import condensation_of

    settings = {k: _canon(getattr(st, k)) for k in KEY_SETTINGS if k not in ("maxh", "condensation")}
    settings["maxh"] = _canon(maxh)
    settings["condensation"] = condensation_of(st, case.hardware)
    return {"kind": "fem", "hardware": hw, "settings": settings}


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
    """(V11 checks, None) when a baseline is stored for this content, else ([], finding text)."""
    found = find_baseline(case, quick, directories)
    if found is None:
        where = ", ".join(str(d) for d in _directories(directories))
        return [], (f"no baseline for case {case.name!r} ({_label(case, quick)} settings): no stored baseline has this "
                    f"hardware and these settings (key {baseline_key(case, quick)[:16]}, searched {where}); V11 not "
                    "checked; `masv baseline update --config FILE --into DIR` stores one")
    data, p = found
    return baseline_checks(data["values"], values, data.get("created", "?")), None


def store_baseline(case, quick: bool, values: dict, directory=None, *, created: str | None = None) -> Path:
    """Store ``values`` as the baseline of this content (atomic write) in ``directory``
    (default: the package's ``baselines/``); an older file with the same key is replaced."""
    d = Path(directory) if directory is not None else BASELINE_DIR
    d.mkdir(parents=True, exist_ok=True)
    doc = key_document(case, quick)
    key = hashlib.sha256(canonical_json(doc).encode("ascii")).hexdigest()
    data = {"format": FORMAT, "version": VERSION, "key": key, "case": case.name, "settings": _label(case, quick),
            "created": created or _dt.datetime.now(_dt.timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ"),
            "values": dict(values), "key_document": doc}
    p = d / baseline_filename(case, quick, key)
    for old in d.glob(f"*--{key[:16]}.json"):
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
            for p in sorted(d.glob("*--*--*.json")):
                data = json.loads(p.read_text(encoding="utf-8"))
                if data.get("case") == case.name and data.get("settings") == label:
                    entry, created = data["values"], data.get("created")
                    old_files.append(p)
            if entry is None:
                continue
            q = label == "quick"
            new = store_baseline(case, q, entry, d, created=created)
            for p in old_files:
                if p != new and p.exists():
                    p.unlink()
            written.append(new)
    return written
