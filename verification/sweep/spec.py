"""The sweep specification: a TOML file naming parameters and their distributions.

Layout::

    [sweep]
    samples = 64              # continuous samples (Latin hypercube or Sobol); --samples overrides
    method = "lhs"            # "lhs" or "sobol" (scipy.stats.qmc, scrambled), seeded
    seed = 1
    metric = "least_phase_margin"   # ranking of the worst samples (smallest first)
    verify_worst = 2          # K worst samples rebuilt in Exudyn and checked (V6-V9); 0: none
    required_gain_margin_db = 6.0     # the octave verdict's requirement of a tolerated sample
    required_phase_margin_deg = 30.0  # (verification.sweep.report; 0: stable with any margin)

    [[parameter]]
    name = "actuator.K_ac"    # every actuator; "actuator[E1-pitch].K_ac" for one
    distribution = "uniform"  # low, high
    low = 0.9
    high = 1.1
    relative = true           # the values multiply the case's nominal value

    [[parameter]]
    name = "load_stiffness_scale"
    distribution = "grid"     # values = [...]: crossed with every continuous sample
    values = [0.5, 1.0, 2.0]

    [[parameter]]
    name = "thrust"           # N, every engine; "thrust[E1]" for one
    distribution = "normal"   # mean, std and the bounds low, high (a truncated normal)
    mean = 1.86e6
    std = 5e4
    low = 1.7e6
    high = 2.0e6

Parameters (SI units):

    actuator.<field>, actuator[<name>].<field>   an ActuatorParams field (paper Section 2)
    load_stiffness_scale                         s, 1: elastic structure stiffness times s
    thrust, thrust[<engine>]                     F_T, N
    zeta                                         damping ratio of the elastic modes, 1
    cutoff_hz                                    MASV cutoff f_c, Hz

Rows: the grid parameters form a full factorial; the continuous parameters are sampled ``samples``
times and the same continuous samples are crossed with every grid point (common random numbers,
so grid points compare like with like).  Without continuous parameters the grid alone is the sweep.
"""
from __future__ import annotations

import dataclasses
import math
import re
from dataclasses import dataclass

from masv.files import read_toml
from masv.params import ActuatorParams
from masv.validation import ValidationError

ACTUATOR_UNITS = {"A_p": "m^2", "K_ac": "N/m", "k_v": "m^3/s/(N m)", "omega_v": "rad/s", "zeta_v": "1",
                  "k_fb": "N m/m", "k_d": "N m/Pa", "tau_d": "s", "k_tm": "N m/A"}
SCALAR_UNITS = {"load_stiffness_scale": "1", "zeta": "1", "cutoff_hz": "Hz", "thrust": "N"}
METRICS = ("least_phase_margin", "least_gain_margin", "least_damping_ratio", "lowest_load_resonance")
METHODS = ("lhs", "sobol")
DISTRIBUTIONS = ("uniform", "normal", "grid")

#: Largest sweep accepted, in rows (continuous samples times grid points).  Every row is held in
#: memory until the table is written: measured about 50 bytes per value, 0.9 kB per row on
#: rs25-simplex (17 values) and about 4 kB on a core stage (8 actuators, some 75 values), so the
#: limit is under 1 GB; and each row costs 0.035 s (rs25-simplex) to 0.2 s (core-stage-ambient
#: --quick) of CPU, so 200,000 rows are 2 to 11 hours of CPU.
MAX_SWEEP_ROWS = 200_000

_NAME = re.compile(r"^(?P<base>actuator|thrust)(\[(?P<target>[^\]]+)\])?(\.(?P<field>\w+))?$")


@dataclass(frozen=True)
class Parameter:
    """One swept parameter.

    ``kind`` is "actuator" (``field`` an ActuatorParams field), "thrust", "load_stiffness_scale",
    "zeta" or "cutoff_hz"; ``target`` an actuator or engine name, "" for all of them."""

    name: str
    kind: str
    field: str
    target: str
    distribution: str
    low: float = math.nan
    high: float = math.nan
    mean: float = math.nan
    std: float = math.nan
    values: tuple = ()
    relative: bool = False

    @property
    def unit(self) -> str:
        if self.relative:
            return "x nominal"
        return ACTUATOR_UNITS[self.field] if self.kind == "actuator" else SCALAR_UNITS[self.kind]

    @property
    def column(self) -> str:
        """The table column: name and unit."""
        return f"{self.name} [{self.unit}]"


@dataclass(frozen=True)
class SweepSpec:
    parameters: tuple
    samples: int = 64
    method: str = "lhs"
    seed: int = 0
    metric: str = "least_phase_margin"
    verify_worst: int = 2
    source: str = ""
    required_gain_margin_db: float = 6.0
    required_phase_margin_deg: float = 30.0

    @property
    def grid(self) -> tuple:
        return tuple(p for p in self.parameters if p.distribution == "grid")

    @property
    def continuous(self) -> tuple:
        return tuple(p for p in self.parameters if p.distribution != "grid")


def _number(where, v) -> float:
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
        raise ValidationError(where, f"expected a finite number, got {v!r}")
    return float(v)


def _integer(where, v, low) -> int:
    if isinstance(v, bool) or not isinstance(v, int) or v < low:
        raise ValidationError(where, f"expected an integer >= {low}, got {v!r}")
    return v


def _kind(where: str, name) -> tuple[str, str, str]:
    if not isinstance(name, str) or not name:
        raise ValidationError(where, f"expected a parameter name, got {name!r}")
    if name in ("load_stiffness_scale", "zeta", "cutoff_hz"):
        return name, "", ""
    m = _NAME.match(name)
    if m is None:
        raise ValidationError(where, f"unknown parameter {name!r}; expected actuator.<field>, actuator[<name>].<field>, "
                                     "load_stiffness_scale, thrust, thrust[<engine>], zeta or cutoff_hz")
    base, target, field = m["base"], m["target"] or "", m["field"] or ""
    if base == "actuator":
        fields = [f.name for f in dataclasses.fields(ActuatorParams)]
        if field not in fields:
            raise ValidationError(where, f"unknown actuator parameter {field!r} in {name!r}; expected one of {fields}")
        return "actuator", field, target
    if field:
        raise ValidationError(where, f"{name!r}: thrust takes no field (thrust or thrust[<engine>])")
    return "thrust", "", target


def _parameter(where: str, t) -> Parameter:
    if not isinstance(t, dict):
        raise ValidationError(where, "expected a table")
    allowed = {"name", "distribution", "low", "high", "mean", "std", "values", "relative"}
    bad = sorted(set(t) - allowed)
    if bad:
        raise ValidationError(where, f"unknown keys {bad}; allowed: {sorted(allowed)}")
    if "name" not in t:
        raise ValidationError(f"{where}.name", "missing")
    kind, field, target = _kind(f"{where}.name", t["name"])
    dist = t.get("distribution")
    if dist not in DISTRIBUTIONS:
        raise ValidationError(f"{where}.distribution", f"expected one of {list(DISTRIBUTIONS)}, got {dist!r}")
    rel = t.get("relative", False)
    if not isinstance(rel, bool):
        raise ValidationError(f"{where}.relative", f"expected true or false, got {rel!r}")
    if rel and kind in ("load_stiffness_scale", "zeta"):
        raise ValidationError(f"{where}.relative", f"{t['name']} takes absolute values (the scale is already a factor; "
                                                   "zeta is a ratio), not relative = true")
    need = {"uniform": {"low", "high"}, "normal": {"mean", "std", "low", "high"}, "grid": {"values"}}[dist]
    for k in sorted(need - set(t)):
        raise ValidationError(f"{where}.{k}", f"missing (a {dist} distribution needs {sorted(need)})")
    for k in sorted(set(t) - need - {"name", "distribution", "relative"}):
        raise ValidationError(f"{where}.{k}", f"not used by a {dist} distribution (it takes {sorted(need)})")
    kw = {}
    if dist == "grid":
        vals = t["values"]
        if not isinstance(vals, list) or not vals:
            raise ValidationError(f"{where}.values", f"expected a non-empty list of numbers, got {vals!r}")
        kw["values"] = tuple(_number(f"{where}.values[{i}]", v) for i, v in enumerate(vals))
        lo, hi = min(kw["values"]), max(kw["values"])
    else:
        for k in need:
            kw[k] = _number(f"{where}.{k}", t[k])
        lo, hi = kw["low"], kw["high"]
        if not lo < hi:
            raise ValidationError(f"{where}.high", f"expected high > low, got low {lo!r}, high {hi!r}")
        if dist == "normal" and not kw["std"] > 0:
            raise ValidationError(f"{where}.std", f"expected a positive standard deviation, got {kw['std']!r}")
    # ranges the physics allows (each checked before any FEM is built)
    positive = kind in ("load_stiffness_scale", "cutoff_hz") or rel or \
        (kind == "actuator" and field not in ("k_d", "k_tm"))
    key = "values" if dist == "grid" else "low"
    if positive and not lo > 0:
        raise ValidationError(f"{where}.{key}", f"{t['name']} must stay positive, got {lo!r}")
    if (kind in ("zeta", "thrust") or field == "k_d") and lo < 0:
        raise ValidationError(f"{where}.{key}", f"{t['name']} must stay >= 0, got {lo!r}")
    if kind == "zeta" and hi >= 1:
        raise ValidationError(f"{where}.{'values' if dist == 'grid' else 'high'}", f"expected a damping ratio below 1, got {hi!r}")
    return Parameter(t["name"], kind, field, target, dist, relative=rel, **kw)


def spec_from_dict(data: dict, source: str = "") -> SweepSpec:
    """Build and validate a :class:`SweepSpec` (errors name the field)."""
    if not isinstance(data, dict):
        raise ValidationError("spec", "expected a table")
    bad = sorted(set(data) - {"sweep", "parameter"})
    if bad:
        raise ValidationError("spec", f"unknown keys {bad}; expected [sweep] and [[parameter]]")
    sw = data.get("sweep", {})
    if not isinstance(sw, dict):
        raise ValidationError("sweep", "expected a table")
    allowed = {"samples", "method", "seed", "metric", "verify_worst", "required_gain_margin_db",
               "required_phase_margin_deg"}
    bad = sorted(set(sw) - allowed)
    if bad:
        raise ValidationError("sweep", f"unknown keys {bad}; allowed: {sorted(allowed)}")
    plist = data.get("parameter")
    if not isinstance(plist, list) or not plist:
        raise ValidationError("parameter", "expected at least one [[parameter]] table")
    params = tuple(_parameter(f"parameter[{i}]", t) for i, t in enumerate(plist))
    seen = set()
    for i, p in enumerate(params):
        if p.name in seen:
            raise ValidationError(f"parameter[{i}].name", f"{p.name!r} is given twice")
        seen.add(p.name)
    method = sw.get("method", "lhs")
    if method not in METHODS:
        raise ValidationError("sweep.method", f"expected one of {list(METHODS)}, got {method!r}")
    metric = sw.get("metric", "least_phase_margin")
    if metric not in METRICS:
        raise ValidationError("sweep.metric", f"expected one of {list(METRICS)}, got {metric!r}")
    seed = _integer("sweep.seed", sw.get("seed", 0), 0)
    req = {}
    for key in ("required_gain_margin_db", "required_phase_margin_deg"):
        if key in sw:
            v = _number(f"sweep.{key}", sw[key])
            if not (v >= 0 and math.isfinite(v)):
                raise ValidationError(f"sweep.{key}", f"expected a finite margin >= 0, got {sw[key]!r}")
            req[key] = v
    spec = SweepSpec(params, _integer("sweep.samples", sw.get("samples", 64), 1), method, seed, metric,
                     _integer("sweep.verify_worst", sw.get("verify_worst", 2), 0), source, **req)
    check_rows(spec, spec.samples, "sweep.samples")
    return spec


def n_rows(spec: SweepSpec, samples: int) -> int:
    """The number of rows of ``spec`` with ``samples`` continuous samples (module docstring)."""
    n = math.prod(len(p.values) for p in spec.grid)
    return n * samples if spec.continuous else n


def check_rows(spec: SweepSpec, samples: int, where: str) -> None:
    """Refuse a sweep above :data:`MAX_SWEEP_ROWS` rows, before any sample is drawn."""
    n = n_rows(spec, samples)
    if n > MAX_SWEEP_ROWS:
        grid = math.prod(len(p.values) for p in spec.grid)
        if not spec.continuous:                   # the grid alone: its values set the size
            raise ValidationError("parameter", f"the grid's {grid:,} points are more rows than the limit of "
                                               f"{MAX_SWEEP_ROWS:,} (each row is held in memory, up to 4 kB, and "
                                               "costs 0.035 to 0.2 s of CPU, measured): expected fewer grid values")
        what = f"{samples:,} samples" + (f" x {grid:,} grid points" if grid > 1 else "")
        raise ValidationError(where, f"{what} are {n:,} rows; the limit is {MAX_SWEEP_ROWS:,} rows (each row is held "
                                     "in memory, up to 4 kB, and costs 0.035 to 0.2 s of CPU, measured): expected at "
                                     f"most {MAX_SWEEP_ROWS // grid:,} samples")


def load_spec(path) -> SweepSpec:
    data = read_toml(path)
    try:
        return spec_from_dict(data, source=str(path))
    except ValidationError as exc:
        raise exc.in_file(path) from exc


def check_against_case(spec: SweepSpec, case) -> None:
    """The spec's parameters exist in ``case`` (actuator and engine names; simplex cases have no
    thrust, elastic modes or cutoff).  Raises ValidationError naming the parameter."""
    if case.kind == "simplex":
        actuators, engines = ("A1",), ()
    else:
        actuators, engines = case.hardware.actuator_names, case.hardware.engine_names
    for i, p in enumerate(spec.parameters):
        where = f"parameter[{i}].name"
        if case.kind == "simplex" and p.kind in ("thrust", "zeta", "cutoff_hz"):
            raise ValidationError(where, f"{p.name!r} does not apply to the simplex case {case.name!r} "
                                         "(one rigid mode, no thrust, no elastic modes)")
        if p.kind == "actuator" and p.target and p.target not in actuators:
            raise ValidationError(where, f"unknown actuator {p.target!r}; actuators: {list(actuators)}")
        if p.kind == "thrust" and p.target and p.target not in engines:
            raise ValidationError(where, f"unknown engine {p.target!r}; engines: {list(engines)}")
        if p.kind == "thrust" and p.relative:
            zero = [e.name for e in case.hardware.engines if (not p.target or e.name == p.target) and e.thrust == 0]
            if zero:
                raise ValidationError(f"parameter[{i}].relative", f"engines {zero} have no nominal thrust in "
                                                                  f"{case.name!r}: give {p.name} in N (relative = false)")
