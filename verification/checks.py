"""One verification check: a quantity computed two ways, the error and the tolerance (SPEC Section 8).

A check always carries both values and both formulations, so a failing check reads as a finding
("MASV gives 9.41 Hz where the full FEM gives 9.50 Hz: 0.95 % > 0.5 %"), never as a bare flag.
"""
from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field

import numpy as np

ERROR_KINDS = ("relative", "absolute", "dB", "deg", "ratio", "flag")


@dataclass(frozen=True)
class Check:
    """Result of one comparison.

    Attributes
    ----------
    id : str
        Verification-matrix id, "V1" ... "V11".
    quantity : str
        What is compared, e.g. "pendulum mode 1 frequency".
    unit : str
        Unit of the values ("Hz", "N/m", "m", "1", ...).
    reference, value : float
        Reference value and the compared value.
    reference_source, value_source : str
        The formulation that produced each ("full FEM", "MASV", "Exudyn", "closed form Eq. 9", ...).
    error : float
        The error in ``error_kind`` units (relative: |v - r|/|r|; absolute: |v - r|; dB; deg).
    error_kind : str
        One of ``ERROR_KINDS``.
    tolerance : float
        Largest acceptable ``error``.
    passed : bool
    note : str
        How the error was measured, or why a check failed.
    signals : tuple
        The signal names the check is about, as data: ``(output, input)`` for a transfer
        (``("x_a[E1-pitch]", "i_c[E1-pitch]")``), ``(signal,)`` for one signal, ``()`` otherwise.
        Code that needs the path reads this, never the display string ``quantity``.
    """

    id: str
    quantity: str
    unit: str
    reference: float
    reference_source: str
    value: float
    value_source: str
    error: float
    error_kind: str
    tolerance: float
    passed: bool
    note: str = ""
    signals: tuple = ()

    def as_dict(self) -> dict:
        d = asdict(self)
        return {
            "id": d["id"], "quantity": d["quantity"], "unit": d["unit"],
            "reference": {"value": _num(d["reference"]), "formulation": d["reference_source"]},
            "compared": {"value": _num(d["value"]), "formulation": d["value_source"]},
            "error": _num(d["error"]), "error_kind": d["error_kind"], "tolerance": _num(d["tolerance"]),
            "passed": bool(d["passed"]), "note": d["note"], "signals": [str(x) for x in d["signals"]],
        }


def _num(x):
    x = float(x)
    if math.isnan(x) or math.isinf(x):
        return str(x)
    return x


def relative_check(id, quantity, unit, reference, reference_source, value, value_source, tolerance, note="",
                   signals=()):
    """Pass when ``|value - reference| <= tolerance * |reference|`` (NaN never passes)."""
    r, v = float(reference), float(value)
    err = abs(v - r) / abs(r) if r != 0 else (0.0 if v == 0 else math.inf)
    ok = bool(np.isfinite(err) and err <= tolerance)
    return Check(id, quantity, unit, r, reference_source, v, value_source, err, "relative", tolerance, ok, note,
                 tuple(signals))


def absolute_check(id, quantity, unit, reference, reference_source, value, value_source, tolerance, note="",
                   signals=()):
    """Pass when ``|value - reference| <= tolerance``."""
    r, v = float(reference), float(value)
    err = abs(v - r)
    ok = bool(np.isfinite(err) and err <= tolerance)
    return Check(id, quantity, unit, r, reference_source, v, value_source, err, "absolute", tolerance, ok, note,
                 tuple(signals))


def bound_check(id, quantity, unit, error, error_kind, tolerance, reference_source, value_source,
                reference=math.nan, value=math.nan, note="", signals=()):
    """A check whose error is computed by the caller (e.g. a largest dB difference over a band)."""
    e = float(error)
    ok = bool(np.isfinite(e) and e <= tolerance)
    return Check(id, quantity, unit, float(reference), reference_source, float(value), value_source, e,
                 error_kind, tolerance, ok, note, tuple(signals))


def flag_check(id, quantity, passed, reference_source, value_source, note="", signals=()):
    """A yes/no property (e.g. "monotone convergence"): error 0 when it holds, 1 when not."""
    return Check(id, quantity, "1", 1.0, reference_source, 1.0 if passed else 0.0, value_source,
                 0.0 if passed else 1.0, "flag", 0.0, bool(passed), note, tuple(signals))


SEVERITIES = ("info", "warning", "critical")


@dataclass(frozen=True)
class Finding:
    """A plain-language statement about the models.

    ``severity``: "critical" for what must be seen next to the verdict whatever the checks say
    (an unstable eigenvalue), "warning" for physically suspicious input, a barely damped mode or a
    loop-break margin below the requirement, "info" for diagnoses and notes.  ``check_id`` ties a finding to
    the checks it explains ("V8"), or is "" when it concerns the whole case.
    """

    text: str
    severity: str = "info"
    check_id: str = ""

    def __post_init__(self):
        if self.severity not in SEVERITIES:
            raise ValueError(f"finding severity: expected one of {SEVERITIES}, got {self.severity!r}")

    def __str__(self) -> str:
        return self.text

    def as_dict(self) -> dict:
        return {"text": self.text, "severity": self.severity, "check_id": self.check_id}


@dataclass
class CaseResult:
    """Everything one case produced: checks, figures (name -> matplotlib Figure), tables, timings.

    ``figure_checks`` maps a figure name to the V-id of the checks it supports ("V8"), so a report
    can put each figure beside its checks.  ``provenance`` holds what identifies the inputs
    (``config_sha256``, ``mesh_sha256``, ...).
    """

    name: str
    description: str = ""
    checks: list = field(default_factory=list)
    figures: dict = field(default_factory=dict)
    figure_checks: dict = field(default_factory=dict)   # figure name -> check id ("V8")
    tables: dict = field(default_factory=dict)     # name -> {"columns": [...], "rows": [[...]]}
    timings: dict = field(default_factory=dict)    # step -> seconds
    settings: dict = field(default_factory=dict)
    findings: list = field(default_factory=list)   # Finding (or plain str, read as severity "info")
    provenance: dict = field(default_factory=dict)  # config_sha256, mesh_sha256, ...
    error: str | None = None                        # set when the case could not run to the end

    def add_finding(self, text: str, severity: str = "info", check_id: str = "") -> None:
        self.findings.append(Finding(str(text), severity, check_id))

    def add_figure(self, name: str, figure, check_id: str) -> None:
        self.figures[name] = figure
        self.figure_checks[name] = check_id

    @property
    def critical_findings(self) -> list:
        return [f for f in self.findings if isinstance(f, Finding) and f.severity == "critical"]

    @property
    def passed(self) -> bool:
        return self.error is None and all(c.passed for c in self.checks)

    @property
    def status(self) -> str:
        if self.error is not None:
            return "error"
        return "pass" if self.passed else "fail"
