"""Verification cases: readable TOML files shipped in ``verification/cases`` (copy one and edit it).

Layout of a case file::

    name = "core-stage-ambient"
    description = "..."
    kind = "fem"                   # "fem" (FEM + MASV + Exudyn) or "simplex"

    [analysis]                     # every key optional; defaults in ANALYSIS_DEFAULTS
    fem_modes = 40                 # elastic FEM modes computed (the rigid gimbal modes come on top)
    cutoff_hz = 100.0              # MASV static/dynamic cutoff f_c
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

Errors name the field in the file where it is written (``core-stage-ambient.toml:hardware.engines[E2].thrust``).
"""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from pathlib import Path

from fem_models.configs import config_names, load_config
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
    zeta: float = 0.0                   # modal damping used on both sides for V6-V9
    band_hz: tuple = (0.5, 30.0)        # V8 frequency-response band
    n_freq: int = 200                   # V8 frequencies
    eig_max_hz: float = 40.0            # V8 closed-loop eigenvalues below this
    step_actuator: str = ""             # V9: actuator stepped (default: the first)
    step_amplitude: float = 1e-4        # V9: A (1 mm of stroke with the reference actuator)
    step_duration: float = 0.4          # V9: s
    step_h: float = 2.5e-4              # V9: s, Exudyn step size (~50 steps per 80 Hz valve period)
    cutoffs_hz: tuple = (45.0, 60.0, 100.0, 200.0)   # V10 cutoff study
    maxh: float | None = None           # mesh size override (m); None: the hardware's

    def __post_init__(self):
        for name in ("fem_modes", "cb_modes", "n_freq"):
            v = getattr(self, name)
            if not isinstance(v, int) or isinstance(v, bool) or v < 0:
                raise ValidationError(f"analysis.{name}", f"expected a non-negative integer, got {v!r}")
        for name in ("cutoff_hz", "eig_max_hz", "step_amplitude", "step_duration", "step_h"):
            v = getattr(self, name)
            if not isinstance(v, (int, float)) or isinstance(v, bool) or not v > 0:
                raise ValidationError(f"analysis.{name}", f"expected a positive number, got {v!r}")
        if self.static_modes not in ("RBE2", "RBE3"):
            raise ValidationError("analysis.static_modes", f"expected 'RBE2' or 'RBE3', got {self.static_modes!r}")
        if not (isinstance(self.zeta, (int, float)) and self.zeta >= 0):
            raise ValidationError("analysis.zeta", f"expected a damping ratio >= 0, got {self.zeta!r}")
        b = tuple(self.band_hz)
        if len(b) != 2 or not 0 < b[0] < b[1]:
            raise ValidationError("analysis.band_hz", f"expected [f_low, f_high] with 0 < f_low < f_high, got {self.band_hz!r}")
        object.__setattr__(self, "band_hz", b)
        c = tuple(float(x) for x in self.cutoffs_hz)
        if len(c) < 2 or any(x <= 0 for x in c) or list(c) != sorted(c):
            raise ValidationError("analysis.cutoffs_hz", f"expected at least two increasing positive cutoffs, got {self.cutoffs_hz!r}")
        object.__setattr__(self, "cutoffs_hz", c)
        if self.maxh is not None and not self.maxh > 0:
            raise ValidationError("analysis.maxh", f"expected a positive mesh size, got {self.maxh!r}")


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

    def settings(self, quick: bool) -> Analysis:
        """The analysis settings, with the [quick] overrides applied when ``quick``."""
        return dataclasses.replace(self.analysis, **self.quick) if quick and self.quick else self.analysis


def _analysis(where: str, data: dict) -> Analysis:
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
    kind = data["kind"]
    if kind not in ("fem", "simplex"):
        raise ValidationError("kind", f"expected 'fem' or 'simplex', got {kind!r}")
    analysis = _analysis("analysis", data.get("analysis", {}))
    quick = data.get("quick", {})
    _analysis("quick", {**dataclasses.asdict(analysis), **quick})     # validate the overrides
    hardware = simplex = None
    if kind == "fem":
        if "hardware" not in data:
            raise ValidationError("hardware", "a 'fem' case needs a [hardware] table")
        hardware = case_hardware(data["hardware"], Path(source).parent if source else Path.cwd())
        if hardware.structure is None:
            raise ValidationError("hardware.structure", "a 'fem' case needs a [hardware.structure] table")
        step = analysis.step_actuator
        if step and step not in hardware.actuator_names:
            raise ValidationError("analysis.step_actuator", f"unknown actuator {step!r}; actuators: {list(hardware.actuator_names)}")
    else:
        simplex = simplex_from_dict(data.get("simplex", {}), where="simplex")
    return Case(str(data["name"]), str(data.get("description", "")), kind, analysis, dict(quick), hardware,
                simplex, source)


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
        return hardware_from_dict(value, where="hardware")
    raise ValidationError("hardware", "expected a configuration name (string), {file = \"...\"} or a [hardware] table, "
                                      f"got {value!r}")


def load_case_file(path) -> Case:
    path = Path(path)
    data = read_toml(path)
    try:
        return case_from_dict(data, source=str(path))
    except ValidationError as exc:
        raise exc.in_file(path) from exc
    except TypeError as exc:
        raise ValidationError(str(path), f"invalid case ({exc})") from exc


def case_names() -> list[str]:
    return sorted(p.stem for p in CASE_DIR.glob("*.toml"))


def case_path(name: str) -> Path:
    p = CASE_DIR / f"{name}.toml"
    if not p.is_file():
        raise ValidationError("case", f"unknown case {name!r}; known: {case_names()}")
    return p


def load_case(name: str) -> Case:
    """An embedded case by name."""
    return load_case_file(case_path(name))
