"""How numbers, checks and findings read in the text table and the HTML page (one definition each).

SPEC Section 8: a check shows both values with their formulations, the error in its kind
("0.03 %", "1.2e-10 m", "0.13 dB"), the tolerance and pass/fail.
"""
from __future__ import annotations

import math
import re

import numpy as np

from ..checks import CaseResult, Check, Finding

CHECK_COLUMNS = ["id", "quantity", "reference", "compared", "error", "tolerance", "result"]
#: The one word per finding severity, the same on the terminal and the page.
SEVERITY_WORDS = {"info": "FINDING", "warning": "WARNING", "critical": "CRITICAL"}


def sig(x, n: int) -> str:
    """``x`` with ``n`` significant digits, short exponents ("1.2e-10", "1.23457e7"), "nan"/"inf"."""
    try:
        x = float(x)
    except (TypeError, ValueError):
        return str(x)
    if math.isnan(x):
        return "nan"
    if math.isinf(x):
        return "inf" if x > 0 else "-inf"
    s = f"{x:.{n}g}"
    return re.sub(r"e([+-])0*(\d+)", lambda m: "e" + ("-" if m.group(1) == "-" else "") + m.group(2), s)


def unit_suffix(unit: str) -> str:
    return "" if unit in ("", "1", "-") else f" {unit}"


def value_text(c: Check, value: float, with_unit: bool) -> str:
    if c.error_kind == "flag":
        return "yes" if value == 1.0 else "no"
    if isinstance(value, float) and math.isnan(value):
        return "-"
    return sig(value, 6) + (unit_suffix(c.unit) if with_unit else "")


def error_text(c: Check, x: float) -> str:
    """An error or tolerance in its kind: "0.03 %", "1.2e-10 m", "0.13 dB", "2.1 deg", "1.5 x"."""
    k = c.error_kind
    if k == "relative":
        return sig(100.0 * x, 2) + " %" if np.isfinite(x) else sig(x, 2)
    if k == "absolute":
        return sig(x, 2) + unit_suffix(c.unit)
    if k == "dB":
        return sig(x, 2) + " dB"
    if k == "deg":
        return sig(x, 2) + " deg"
    if k == "ratio":
        return sig(x, 3) + " x"
    return sig(x, 2)


def check_cells(c: Check) -> list[str]:
    """The row of one check: id, quantity, reference, compared, error, tolerance, PASS/FAIL."""
    if c.error_kind == "flag":
        err = "ok" if c.passed else "NO"
        tol = "-"
    else:
        err = error_text(c, c.error)
        tol = "<= " + error_text(c, c.tolerance)
    ref = f"{value_text(c, c.reference, True)} ({c.reference_source})"
    cmp_ = f"{value_text(c, c.value, False)} ({c.value_source})"
    return [c.id, c.quantity, ref, cmp_, err, tol, "PASS" if c.passed else "FAIL"]


def seconds(x) -> str:
    try:
        x = float(x)
    except (TypeError, ValueError):
        return str(x)
    return sig(x, 3) + " s"


def total_time(case: CaseResult):
    t = case.timings or {}
    if "total" in t:
        return t["total"]
    vals = [v for v in t.values() if isinstance(v, (int, float, np.floating, np.integer))
            and not isinstance(v, bool)]
    return float(sum(vals)) if vals else None


def cell(v) -> str:
    if isinstance(v, bool) or v is None:
        return str(v)
    if isinstance(v, (float, np.floating)):
        return sig(v, 6)
    return str(v)


# --------------------------------------------------------------------------- findings

def as_finding(f) -> Finding:
    """A finding as a ``Finding``: plain strings are "info", except those starting with "UNSTABLE"
    (the runner's unstable-eigenvalue statement), which are "critical"."""
    if isinstance(f, Finding):
        return f
    text = str(f)
    return Finding(text, "critical" if text.lstrip().upper().startswith("UNSTABLE") else "info", "")


def case_findings(case: CaseResult) -> list[Finding]:
    return [as_finding(f) for f in (case.findings or [])]


def critical_findings(case: CaseResult) -> list[Finding]:
    """Findings that must be shown next to the verdict (``Finding.severity == "critical"``)."""
    return [f for f in case_findings(case) if f.severity == "critical"]


# --------------------------------------------------------------------------- summary

def summary(results) -> dict:
    """Counts over all checks and cases; ``all_passed``: every case has status "pass"."""
    checks = [c for r in results for c in r.checks]
    passed = sum(1 for c in checks if c.passed)
    statuses = [r.status for r in results]
    return {
        "checks": len(checks), "passed": passed, "failed": len(checks) - passed,
        "cases": len(results), "cases_passed": statuses.count("pass"),
        "cases_failed": statuses.count("fail"), "cases_error": statuses.count("error"),
        "all_passed": all(s == "pass" for s in statuses),
        "critical_findings": sum(len(critical_findings(r)) for r in results),
    }


def verdict(s: dict) -> tuple[str, str]:
    """(css class, text) of the run's verdict from a ``summary`` dict.

    "ALL PASSED" only when every case passed and no finding is critical; passed checks with a
    critical finding read "ALL CHECKS PASSED, N CRITICAL FINDING(S)" in the warning colour."""
    n_crit = int(s.get("critical_findings", 0))
    crit = f"{n_crit} CRITICAL FINDING{'S' if n_crit != 1 else ''}"
    if s["all_passed"]:
        if n_crit:
            return "critical", f"ALL CHECKS PASSED, {crit}"
        return "pass", "ALL PASSED"
    cls = "error" if s["cases_error"] and not s["cases_failed"] else "fail"
    return cls, "NOT ALL PASSED" + (f", {crit}" if n_crit else "")


def summary_line(s: dict) -> str:
    return (f"{s['checks']} checks: {s['passed']} passed, {s['failed']} failed; "
            f"cases: {s['cases_passed']} passed, {s['cases_failed']} failed, {s['cases_error']} error"
            f" -> {verdict(s)[1]}")


def slug(name: str) -> str:
    s = re.sub(r"[^A-Za-z0-9._-]+", "_", str(name)).strip("._")
    return s or "unnamed"


def figure_files(results: list[CaseResult]) -> list[list[tuple[str, str]]]:
    """Per case, ``(figure name, relative PNG path)`` pairs, ``<case>/<figure>.png`` with names made
    file-system safe and unique (the same paths the report writes and the JSON lists)."""
    used_dirs: set[str] = set()
    out = []
    for case in results:
        d = base = slug(case.name)
        k = 2
        while d.lower() in used_dirs:
            d, k = f"{base}_{k}", k + 1
        used_dirs.add(d.lower())
        used: set[str] = set()
        pairs = []
        for fname in (case.figures or {}):
            f = fb = slug(fname)
            k = 2
            while f.lower() in used:
                f, k = f"{fb}_{k}", k + 1
            used.add(f.lower())
            pairs.append((str(fname), f"{d}/{f}.png"))
        out.append(pairs)
    return out
