"""Verification cases: readable TOML files shipped in ``verification/cases`` (copy one and edit it).

Layout of a case file::

    name = "core-stage-ambient"
    description = "..."
    kind = "fem"                   # "fem" (FEM + MASV + Exudyn) or "simplex"

    [analysis]                     # every key optional; defaults in ANALYSIS_DEFAULTS
    fem_modes = 40                 # elastic FEM modes computed (the rigid gimbal modes come on top)
    cutoff_hz = 100.0              # MASV static/dynamic cutoff f_c
    damping = { model = "stiffness", zeta = 0.005, f_ref_hz = "load_resonance" }   # the default
    ...

    [quick]                        # overrides of [analysis] (and maxh) for --quick
    maxh = 0.45

    hardware = "core-stage-ambient"    # kind = "fem": the hardware, given in one of three ways

    [simplex]                      # kind = "simplex": [simplex.actuator], [simplex.load]

The hardware of a ``fem`` case (layout of :mod:`fem_models.hardware.description`) is given once:

* ``hardware = "core-stage-ambient"``: the name of a configuration shipped in
  ``fem_models/configs`` (the embedded cases do this, so the shipped hardware exists once);
* ``hardware = { file = "my-stand.toml" }``: a hardware TOML file, relative to the case file's
  directory (or absolute);
* a full ``[hardware]`` table embedded in the case file (``[hardware.structure]``,
  ``[[hardware.engines]]``, ``[[hardware.actuators]]``), for a self-contained user case.

The structure is generated (``generator`` + ``maxh``) or imported: ``[hardware.structure] file =
"vehicle.npz"`` (a ``masv-femesh`` file written by ``masv import``) or ``file = "interface.toml"``
(an interface description, imported on the fly), relative to the file the table is in.  An
imported structure has no mesh size: ``maxh`` in ``[analysis]`` or ``[quick]`` is an error, and
V4 runs on the model itself when it is small enough for a dense all-mode solve, else it is reported
as not applicable (no generator to coarsen the mesh with).

Errors name the field in the file where it is written (``core-stage-ambient.toml:hardware.engines[E2].thrust``).
"""
from __future__ import annotations

import copy
import dataclasses
import math

import numpy as np
from dataclasses import dataclass, field
from pathlib import Path

from fem_models.configs import config_names, load_config
from fem_models.damping import StructuralDamping, damping_from_dict
from fem_models.hardware import Hardware, hardware_from_dict, load_hardware
from masv.files import read_toml
from masv.validation import ValidationError, check_keys

from .simplex_case import simplex_from_dict

CASE_DIR = Path(__file__).resolve().parent / "cases"
DEFAULT_CASE = "core-stage-ambient"


@dataclass(frozen=True)
class Analysis:
    """Settings of one verification run (SI units; frequencies in Hz)."""

    fem_modes: int = 40                 # elastic FEM modes computed
    cutoff_hz: float = 100.0            # MASV cutoff
    residual: bool = True               # exact residual flexibility in MASV
    cb_modes: int = 40                  # Exudyn Craig-Bampton fixed-interface modes
    static_modes: str = "RBE2"          # Exudyn static modes
    damping: StructuralDamping = StructuralDamping()   # structural damping, both formulations (SPEC 4.4)
    band_hz: tuple = (0.5, 30.0)        # V8 frequency-response band
    n_freq: int = 200                   # V8 frequencies
    eig_max_hz: float = 40.0            # V8 closed-loop eigenvalues below this
    step_actuator: str = ""             # V9: actuator stepped (default: the first)
    step_amplitude: float = 1e-4        # V9: A (1 mm of stroke with the reference actuator)
    step_duration: float = 0.4          # V9: s
    step_h: float = 2.5e-4              # V9: s, Exudyn step size (~50 steps per 80 Hz valve period)
    cutoffs_hz: tuple = (45.0, 60.0, 100.0, 200.0)   # V10 cutoff study
    maxh: float | None = None           # mesh size override (m); None: the hardware's
    condensation: str | None = None     # MASV static condensation "loaded" (SPEC 4.5) or "paper" (Eqs. 52-61);
    #                                     None: "loaded" when K_tilde is non-zero (thrust, gravity, K_n), else "paper"
    damped_static_modes: bool = True    # MASV's static modes and residual Kelvin-Voigt (damped) with C = beta K
    #                                     (masv.model, beyond the paper); false: the paper's quasi-static form
    gimbal_residual: bool = True        # the gimbal ports' residual vectors in the FE modal data (SPEC 4.6):
    #                                     the gimbal spring, gravity and thrust reach the structure's exact
    #                                     compliance; false: they act on the computed modes only (the paper's)

    def __post_init__(self):
        # strict TOML types: an integer is a TOML integer, a number a TOML int or float,
        # a flag a TOML boolean, never a string or a bool read as something else
        for name in ("fem_modes", "cb_modes", "n_freq"):
            v = getattr(self, name)
            if not _is_int(v):
                raise ValidationError(f"analysis.{name}", f"expected an integer, got {_shown(v)}")
        if self.fem_modes < 1:
            raise ValidationError("analysis.fem_modes", f"expected at least 1 elastic mode, got {self.fem_modes}")
        if self.cb_modes < 0:
            raise ValidationError("analysis.cb_modes", f"expected a non-negative integer, got {self.cb_modes}")
        if self.n_freq < 2:
            raise ValidationError("analysis.n_freq", f"expected at least 2 frequencies, got {self.n_freq}")
        for name in ("cutoff_hz", "eig_max_hz", "step_amplitude", "step_duration", "step_h"):
            v = getattr(self, name)
            if not _is_number(v) or not math.isfinite(v) or not v > 0:
                raise ValidationError(f"analysis.{name}", f"expected a finite positive number, got {_shown(v)}")
        if not isinstance(self.residual, bool):
            raise ValidationError("analysis.residual", f"expected true or false, got {_shown(self.residual)}")
        for name in ("damped_static_modes", "gimbal_residual"):
            if not isinstance(getattr(self, name), bool):
                raise ValidationError(f"analysis.{name}", f"expected true or false, got {_shown(getattr(self, name))}")
        if not isinstance(self.static_modes, str) or self.static_modes not in ("RBE2", "RBE3"):
            raise ValidationError("analysis.static_modes", f"expected 'RBE2' or 'RBE3', got {_shown(self.static_modes)}")
        if not isinstance(self.step_actuator, str):
            raise ValidationError("analysis.step_actuator", f"expected an actuator name (a string), got {_shown(self.step_actuator)}")
        object.__setattr__(self, "damping", damping_from_dict(self.damping, "analysis.damping"))
        b = self.band_hz
        if (not isinstance(b, (list, tuple)) or len(b) != 2 or not all(_is_number(x) and math.isfinite(x) for x in b)
                or not 0 < b[0] < b[1]):
            raise ValidationError("analysis.band_hz", f"expected [f_low, f_high] in Hz, finite, 0 < f_low < f_high, got {_shown(b)}")
        object.__setattr__(self, "band_hz", tuple(float(x) for x in b))
        c = self.cutoffs_hz
        if (not isinstance(c, (list, tuple)) or len(c) < 2 or not all(_is_number(x) and math.isfinite(x) and x > 0 for x in c)
                or any(y <= x for x, y in zip(c, c[1:]))):
            raise ValidationError("analysis.cutoffs_hz",
                                  f"expected at least two strictly increasing finite positive cutoffs in Hz, got {_shown(c)}")
        object.__setattr__(self, "cutoffs_hz", tuple(float(x) for x in c))
        if self.condensation is not None and (not isinstance(self.condensation, str)
                                              or self.condensation not in ("loaded", "paper")):
            raise ValidationError("analysis.condensation", f"expected 'loaded' or 'paper', got {_shown(self.condensation)}")
        if self.maxh is not None and (not _is_number(self.maxh) or not math.isfinite(self.maxh) or not self.maxh > 0):
            raise ValidationError("analysis.maxh", f"expected a finite positive mesh size in m, got {_shown(self.maxh)}")


def condensation_of(settings: Analysis, hardware) -> str:
    """The MASV static condensation of a run: the case's ``[analysis] condensation``, or by default
    ``"loaded"`` (SPEC 4.5) whenever ``K_tilde`` (SPEC 4.2) is non-zero: any engine with thrust, a
    gimbal spring ``K_n`` (or damper ``D_n``, which acts on the damped static modes, ``masv.model``),
    or gravity on an engine; else the paper's (Eqs. 52-61, identical there)."""
    if settings.condensation is not None:
        return settings.condensation
    gravity = bool(np.any(np.asarray(hardware.gravity, float) != 0))
    loaded = any(e.thrust != 0 or np.any(np.asarray(e.K_n) != 0) or np.any(np.asarray(e.D_n) != 0) or gravity
                 for e in hardware.engines)
    return "loaded" if loaded else "paper"


def _is_int(v) -> bool:
    return isinstance(v, int) and not isinstance(v, bool)


def _is_number(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def _shown(v) -> str:
    """A value as the user wrote it, with its TOML type when that is the problem."""
    kind = {bool: "a boolean", str: "a string", list: "an array", dict: "a table", int: "an integer",
            float: "a float", tuple: "an array"}.get(type(v), type(v).__name__)
    return f"{v!r} ({kind})"


def check_zeta(field: str, value) -> float:
    """A modal damping ratio: a number (not a string or a boolean), finite, in [0, 1).

    The same rule for ``[analysis].zeta`` in the TOML and ``--zeta`` on the command line."""
    if not _is_number(value) or not math.isfinite(value) or not 0 <= value < 1:
        raise ValidationError(field, f"expected a modal damping ratio, a finite number in [0, 1), got {_shown(value)}")
    return float(value)


@dataclass(frozen=True)
class Case:
    name: str
    description: str
    kind: str
    analysis: Analysis
    quick: dict = field(default_factory=dict)
    hardware: Hardware | None = None
    simplex: tuple | None = None            # (ActuatorParams, RigidLoad)
    source: str = ""
    #: The case table as the user wrote it (parsed TOML, before defaults and presets are applied):
    #: what the V11 baseline key is made of (verification.baseline).
    written: dict = field(default_factory=dict, compare=False, repr=False)

    def settings(self, quick: bool) -> Analysis:
        """The analysis settings, with the [quick] overrides applied when ``quick``."""
        return dataclasses.replace(self.analysis, **self.quick) if quick and self.quick else self.analysis


def _analysis(where: str, data: dict) -> Analysis:
    """``where`` is the table as the user writes it: ``[analysis]`` or ``[quick]``."""
    check_keys(where, data, {f.name for f in dataclasses.fields(Analysis)})
    try:
        return Analysis(**data)
    except ValidationError as exc:
        raise ValidationError(f"{where}.{exc.field.split('.', 1)[-1]}", exc.message) from exc


def case_from_dict(data: dict, source: str = "") -> Case:
    """Build and validate a :class:`Case` (errors name the field)."""
    check_keys("case", data, {"name", "description", "kind", "analysis", "quick", "hardware", "simplex"})
    for key in ("name", "kind"):
        if key not in data:
            raise ValidationError(key, "missing")
    for key in ("name", "description", "kind"):
        if key in data and not isinstance(data[key], str):
            raise ValidationError(key, f"expected a string, got {_shown(data[key])}")
    if not data["name"]:
        raise ValidationError("name", "expected a non-empty case name")
    kind = data["kind"]
    if kind not in ("fem", "simplex"):
        raise ValidationError("kind", f"expected 'fem' or 'simplex', got {kind!r}")
    analysis = _analysis("[analysis]", data.get("analysis", {}))
    quick = data.get("quick", {})
    if not isinstance(quick, dict):
        raise ValidationError("[quick]", f"expected a table, got {_shown(quick)}")
    _analysis("[quick]", {**dataclasses.asdict(analysis), **quick})     # validate the overrides
    hardware = simplex = None
    if kind == "fem":
        if "hardware" not in data:
            raise ValidationError("hardware", "a 'fem' case needs a [hardware] table")
        hardware = case_hardware(data["hardware"], Path(source).parent if source else Path.cwd())
        if hardware.structure is None:
            raise ValidationError("hardware.structure", "a 'fem' case needs a [hardware.structure] table")
        if hardware.structure.imported:
            for where, table in (("[analysis]", data.get("analysis", {})), ("[quick]", quick)):
                if "maxh" in table:
                    raise ValidationError(f"{where}.maxh", "the structure is an imported model "
                                                           f"({Path(hardware.structure.file).name}): it has no mesh size to set")
        if hardware.boundary == "free" and np.any(hardware.gravity):
            raise ValidationError("hardware.gravity", "a free (flight) structure needs zero gravity: under gravity "
                                  "it falls and has no static equilibrium to linearise about (a uniform field does not "
                                  "enter its relative dynamics), got " + str(list(hardware.gravity)))
        for e in hardware.engines:
            if hardware.boundary == "free" and e.thrust:
                raise ValidationError(f"hardware.engines[{e.name}].thrust", "a free (flight) structure under thrust "
                                      "accelerates and has no static equilibrium: the loaded flight state is not "
                                      f"modelled, expected 0, got {e.thrust}")
        for where, step in (("[analysis]", analysis.step_actuator), ("[quick]", quick.get("step_actuator", ""))):
            if step and step not in hardware.actuator_names:
                raise ValidationError(f"{where}.step_actuator",
                                      f"unknown actuator {step!r}; actuators: {list(hardware.actuator_names)}")
    else:
        simplex = simplex_from_dict(data.get("simplex", {}), where="simplex")
    return Case(data["name"], data.get("description", ""), kind, analysis, dict(quick), hardware,
                simplex, source, copy.deepcopy(data))


def case_hardware(value, base_dir: Path) -> Hardware:
    """The ``hardware`` of a case: a shipped configuration's name, ``{file = "..."}`` (relative to
    ``base_dir``, the case file's directory) or an embedded table (see the module docstring)."""
    if isinstance(value, str):
        if value not in config_names():
            raise ValidationError("hardware", f"unknown hardware configuration {value!r}; shipped: {config_names()} "
                                              "(or give {file = \"...\"} or a [hardware] table)")
        return load_config(value)
    if isinstance(value, dict) and set(value) == {"file"}:
        f = value["file"]
        if not isinstance(f, str) or not f:
            raise ValidationError("hardware.file", f"expected a file name (string), got {f!r}")
        path = Path(f) if Path(f).is_absolute() else base_dir / f
        return load_hardware(path)
    if isinstance(value, dict):
        return hardware_from_dict(value, where="hardware", base=base_dir)
    raise ValidationError("hardware", "expected a configuration name (string), {file = \"...\"} or a [hardware] table, "
                                      f"got {value!r}")


def load_case_file(path) -> Case:
    path = Path(path)
    data = read_toml(path)
    try:
        return case_from_dict(data, source=str(path))
    except ValidationError as exc:
        raise exc.in_file(path) from exc
    except (TypeError, ValueError) as exc:      # a malformed table the field checks did not name
        raise ValidationError(str(path), f"invalid case ({type(exc).__name__}: {exc})") from exc


def case_names() -> list[str]:
    return sorted(p.stem for p in CASE_DIR.glob("*.toml"))


def case_path(name: str) -> Path:
    p = CASE_DIR / f"{name}.toml"
    if not p.is_file():
        from .commands_common import did_you_mean
        hint = did_you_mean(name, case_names())
        raise ValidationError("case", f"unknown case {name!r}{hint}{' ' if hint else '; '}known: {case_names()}")
    return p


def load_case(name: str) -> Case:
    """An embedded case by name."""
    return load_case_file(case_path(name))
