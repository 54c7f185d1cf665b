"""Reports of a verification run: terminal table, JSON ("masv-verify" v1), HTML page and PNG figures.

SPEC Section 8: every check reports the quantity, both values with their formulations, the error,
the tolerance and pass/fail, in a report a person can read (tables and plots) and in JSON.

Public API
----------
format_table(results, include_tables=False) -> str
    Fixed-width text table for the terminal.
results_to_json(results, *, command, settings) -> dict
    JSON-ready dict following the schema below (only str/int/float/bool/None/list/dict, no NaN).
validate_results_json(obj) -> None
    Raise ``ValueError`` naming the first missing or ill-typed field.
write_report(results, out_dir, *, command, settings, json_path=None) -> Path
    Write ``results.json``, ``report.html``, ``report.txt`` and ``<case>/<figure>.png`` into
    ``out_dir`` atomically (all or nothing).

JSON schema "masv-verify", version 1
------------------------------------
(Also in ``verification/SCHEMA.md``.)  Non-finite numbers are written as the strings ``"nan"``,
``"inf"``, ``"-inf"``, so the file is strict JSON.  A *number* below is a JSON number or one of
those three strings.

::

    {
      "schema": "masv-verify",              # str, constant
      "version": 1,                         # int, constant
      "created": "2025-01-01T12:00:00Z",    # str, ISO 8601 UTC
      "command": "masv verify ...",         # str, the command line that produced the run
      "settings": {...},                    # object, run-wide settings (free form)
      "summary": {
        "checks": int, "passed": int, "failed": int,           # over all checks of all cases
        "cases": int, "cases_passed": int, "cases_failed": int, "cases_error": int,
        "all_passed": bool                  # every case has status "pass" (true for no cases)
      },
      "cases": [{
        "name": str, "description": str,
        "status": "pass" | "fail" | "error",
        "error": str | null,                # why the case could not run to the end
        "timings": {step: number},          # seconds
        "settings": {...},                  # free form
        "findings": [str],                  # plain-language statements
        "tables": {name: {"columns": [str], "rows": [[...]]}},
        "figures": [str],                   # PNG paths relative to the report directory
        "checks": [{
          "id": str, "quantity": str, "unit": str,
          "reference": {"value": number, "formulation": str},
          "compared":  {"value": number, "formulation": str},
          "error": number, "error_kind": "relative"|"absolute"|"dB"|"deg"|"ratio"|"flag",
          "tolerance": number, "passed": bool, "note": str
        }]
      }]
    }

A relative ``error`` / ``tolerance`` is a fraction (0.005 = 0.5 %); absolute ones are in ``unit``.
"""
from __future__ import annotations

import contextlib
import dataclasses
import datetime as _dt
import enum
import html
import json
import math
import os
import re
import shutil
import tempfile
import uuid
from pathlib import Path, PurePath
from urllib.parse import quote

import numpy as np

from masv.files import atomic_write_text

from .checks import ERROR_KINDS, CaseResult, Check

SCHEMA_NAME = "masv-verify"
SCHEMA_VERSION = 1
STATUSES = ("pass", "fail", "error")
FIGURE_DPI = 110

__all__ = ["SCHEMA_NAME", "SCHEMA_VERSION", "format_table", "results_to_json",
           "validate_results_json", "write_report", "json_safe", "figure_files"]


# --------------------------------------------------------------------------- number formatting

def _sig(x, n: int) -> str:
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


def _unit_suffix(unit: str) -> str:
    return "" if unit in ("", "1", "-") else f" {unit}"


def _value_text(c: Check, value: float, with_unit: bool) -> str:
    if c.error_kind == "flag":
        return "yes" if value == 1.0 else "no"
    if isinstance(value, float) and math.isnan(value):
        return "-"
    return _sig(value, 6) + (_unit_suffix(c.unit) if with_unit else "")


def _error_text(c: Check, x: float) -> str:
    """An error or tolerance in its kind: "0.03 %", "1.2e-10 m", "0.13 dB", "2.1 deg", "1.5 x"."""
    k = c.error_kind
    if k == "relative":
        return _sig(100.0 * x, 2) + " %" if np.isfinite(x) else _sig(x, 2)
    if k == "absolute":
        return _sig(x, 2) + _unit_suffix(c.unit)
    if k == "dB":
        return _sig(x, 2) + " dB"
    if k == "deg":
        return _sig(x, 2) + " deg"
    if k == "ratio":
        return _sig(x, 3) + " x"
    return _sig(x, 2)


def _check_cells(c: Check) -> list[str]:
    """The row of one check: id, quantity, reference, compared, error, tolerance, PASS/FAIL."""
    if c.error_kind == "flag":
        err = "ok" if c.passed else "NO"
        tol = "-"
    else:
        err = _error_text(c, c.error)
        tol = "<= " + _error_text(c, c.tolerance)
    ref = f"{_value_text(c, c.reference, True)} ({c.reference_source})"
    cmp_ = f"{_value_text(c, c.value, False)} ({c.value_source})"
    return [c.id, c.quantity, ref, cmp_, err, tol, "PASS" if c.passed else "FAIL"]


_CHECK_COLUMNS = ["id", "quantity", "reference", "compared", "error", "tolerance", "result"]


def _seconds(x) -> str:
    try:
        x = float(x)
    except (TypeError, ValueError):
        return str(x)
    return _sig(x, 3) + " s"


def _total_time(case: CaseResult):
    t = case.timings or {}
    if "total" in t:
        return t["total"]
    vals = [v for v in t.values() if isinstance(v, (int, float, np.floating, np.integer))
            and not isinstance(v, bool)]
    return float(sum(vals)) if vals else None


def _cell(v) -> str:
    if isinstance(v, bool) or v is None:
        return str(v)
    if isinstance(v, (float, np.floating)):
        return _sig(v, 6)
    return str(v)


# --------------------------------------------------------------------------- terminal table

def _fixed_width(rows: list[list[str]], header: list[str] | None = None, indent: str = "  ") -> list[str]:
    allrows = ([header] if header else []) + rows
    if not allrows:
        return []
    ncol = max(len(r) for r in allrows)
    allrows = [list(r) + [""] * (ncol - len(r)) for r in allrows]
    widths = [max(len(r[j]) for r in allrows) for j in range(ncol)]
    lines = []
    for i, r in enumerate(allrows):
        lines.append((indent + " | ".join(s.ljust(w) for s, w in zip(r, widths))).rstrip())
        if header and i == 0:
            lines.append(indent + "-+-".join("-" * w for w in widths))
    return lines


def _summary(results) -> dict:
    checks = [c for r in results for c in r.checks]
    passed = sum(1 for c in checks if c.passed)
    statuses = [r.status for r in results]
    return {
        "checks": len(checks), "passed": passed, "failed": len(checks) - passed,
        "cases": len(results), "cases_passed": statuses.count("pass"),
        "cases_failed": statuses.count("fail"), "cases_error": statuses.count("error"),
        "all_passed": all(s == "pass" for s in statuses),
    }


def _summary_line(s: dict) -> str:
    return (f"{s['checks']} checks: {s['passed']} passed, {s['failed']} failed; "
            f"cases: {s['cases_passed']} passed, {s['cases_failed']} failed, {s['cases_error']} error"
            f" -> {'ALL PASSED' if s['all_passed'] else 'NOT ALL PASSED'}")


def format_table(results: list[CaseResult], include_tables: bool = False) -> str:
    """Fixed-width text report of ``results`` for the terminal.

    Parameters
    ----------
    results : list of CaseResult
    include_tables : bool
        Also print each case's ``tables`` (used for ``report.txt``).

    Returns
    -------
    str
        Per case a header line (name, status, total time), error and findings, one row per check
        (id | quantity | reference | compared | error | tolerance | PASS/FAIL, notes of failing
        checks below), and a final summary line "N checks: P passed, F failed; cases: ...".
    """
    out: list[str] = []
    for case in results:
        total = _total_time(case)
        head = f"== {case.name} [{case.status.upper()}]"
        if total is not None:
            head += f"  total {_seconds(total)}"
        nc = len(case.checks)
        head += f"  ({nc - sum(not c.passed for c in case.checks)}/{nc} checks passed)"
        out.append(head)
        if case.description:
            out.append(f"  {case.description}")
        if case.error is not None:
            for i, line in enumerate(str(case.error).splitlines() or [""]):
                out.append(("  ERROR: " if i == 0 else "         ") + line)
        for f in case.findings:
            out.append(f"  FINDING: {f}")
        if case.checks:
            rows = [_check_cells(c) for c in case.checks]
            lines = _fixed_width(rows, _CHECK_COLUMNS)
            # notes of failing checks go under their row
            body = lines[:2]
            for c, line in zip(case.checks, lines[2:]):
                body.append(line)
                if not c.passed and c.note:
                    body.append(f"      note: {c.note}")
            out.extend(body)
        elif case.error is None:
            out.append("  (no checks)")
        if include_tables:
            for tname, tab in (case.tables or {}).items():
                out.append(f"  table {tname}:")
                cols = [str(x) for x in tab.get("columns", [])]
                rows = [[_cell(v) for v in row] for row in tab.get("rows", [])]
                out.extend(_fixed_width(rows, cols or None, indent="    "))
        out.append("")
    out.append(_summary_line(_summary(results)))
    return "\n".join(out) + "\n"


# --------------------------------------------------------------------------- JSON

def json_safe(o):
    """Convert ``o`` into strict-JSON values: NaN/inf -> "nan"/"inf"/"-inf", numpy -> lists/scalars,
    complex -> {"real", "imag"}, paths -> str, dataclasses -> dicts, anything else -> ``str(o)``."""
    if o is None or isinstance(o, (bool, str)):
        return o
    if isinstance(o, (np.bool_,)):
        return bool(o)
    if isinstance(o, (int, np.integer)):
        return int(o)
    if isinstance(o, (float, np.floating)):
        x = float(o)
        if math.isnan(x):
            return "nan"
        if math.isinf(x):
            return "inf" if x > 0 else "-inf"
        return x
    if isinstance(o, (complex, np.complexfloating)):
        return {"real": json_safe(o.real), "imag": json_safe(o.imag)}
    if isinstance(o, np.ndarray):
        return json_safe(o.tolist())
    if isinstance(o, dict):
        return {str(k): json_safe(v) for k, v in o.items()}
    if isinstance(o, (list, tuple)):
        return [json_safe(v) for v in o]
    if isinstance(o, (set, frozenset)):
        return [json_safe(v) for v in sorted(o, key=str)]
    if isinstance(o, PurePath):
        return str(o)
    if isinstance(o, enum.Enum):
        return json_safe(o.value)
    if dataclasses.is_dataclass(o) and not isinstance(o, type):
        return json_safe(dataclasses.asdict(o))
    return str(o)


def _slug(name: str) -> str:
    s = re.sub(r"[^A-Za-z0-9._-]+", "_", str(name)).strip("._")
    return s or "unnamed"


def figure_files(results: list[CaseResult]) -> list[list[tuple[str, str]]]:
    """Per case, ``(figure name, relative PNG path)`` pairs, ``<case>/<figure>.png`` with names made
    file-system safe and unique (the same paths ``write_report`` writes and the JSON lists)."""
    used_dirs: set[str] = set()
    out = []
    for case in results:
        d = base = _slug(case.name)
        k = 2
        while d.lower() in used_dirs:
            d, k = f"{base}_{k}", k + 1
        used_dirs.add(d.lower())
        used: set[str] = set()
        pairs = []
        for fname in (case.figures or {}):
            f = fb = _slug(fname)
            k = 2
            while f.lower() in used:
                f, k = f"{fb}_{k}", k + 1
            used.add(f.lower())
            pairs.append((str(fname), f"{d}/{f}.png"))
        out.append(pairs)
    return out


def _created_now() -> str:
    return _dt.datetime.now(_dt.timezone.utc).replace(microsecond=0).isoformat().replace("+00:00", "Z")


def results_to_json(results: list[CaseResult], *, command: str, settings: dict) -> dict:
    """The run as a "masv-verify" version-1 document (see the module docstring / SCHEMA.md).

    Returns a dict of plain JSON values only (no NaN), so ``json.dumps(..., allow_nan=False)``
    succeeds.
    """
    figs = figure_files(results)
    cases = []
    for case, pairs in zip(results, figs):
        cases.append({
            "name": str(case.name),
            "description": str(case.description or ""),
            "status": case.status,
            "error": None if case.error is None else str(case.error),
            "timings": json_safe(dict(case.timings or {})),
            "settings": json_safe(dict(case.settings or {})),
            "findings": [str(f) for f in (case.findings or [])],
            "tables": json_safe(dict(case.tables or {})),
            "figures": [rel for _, rel in pairs],
            "checks": [json_safe(c.as_dict()) for c in case.checks],
        })
    return {
        "schema": SCHEMA_NAME,
        "version": SCHEMA_VERSION,
        "created": _created_now(),
        "command": str(command),
        "settings": json_safe(dict(settings or {})),
        "summary": _summary(results),
        "cases": cases,
    }


_NONFINITE = ("nan", "inf", "-inf")


def _is_number(v) -> bool:
    return (isinstance(v, (int, float)) and not isinstance(v, bool)) or v in _NONFINITE


def _is_int(v) -> bool:
    return isinstance(v, int) and not isinstance(v, bool)


def _need(obj: dict, key: str, path: str, test, expected: str):
    where = f"{path}.{key}" if path else key
    if key not in obj:
        raise ValueError(f"{where}: missing field (expected {expected})")
    v = obj[key]
    if not test(v):
        raise ValueError(f"{where}: expected {expected}, got {type(v).__name__} {v!r:.60}")
    return v


def validate_results_json(obj) -> None:
    """Check that ``obj`` (parsed JSON) is a valid "masv-verify" version-1 document.

    Raises
    ------
    ValueError
        Naming the first missing or ill-typed field as a dotted path, e.g.
        ``"cases[0].checks[2].tolerance: missing field (expected a number)"``.
    """
    is_dict = lambda v: isinstance(v, dict)  # noqa: E731
    is_str = lambda v: isinstance(v, str)  # noqa: E731
    if not isinstance(obj, dict):
        raise ValueError(f"document: expected a JSON object, got {type(obj).__name__}")
    _need(obj, "schema", "", lambda v: v == SCHEMA_NAME, f"the string {SCHEMA_NAME!r}")
    _need(obj, "version", "", lambda v: _is_int(v) and v == SCHEMA_VERSION, f"the integer {SCHEMA_VERSION}")
    _need(obj, "created", "", lambda v: is_str(v) and _parse_iso(v), "an ISO 8601 UTC time string")
    _need(obj, "command", "", is_str, "a string")
    _need(obj, "settings", "", is_dict, "an object")
    summ = _need(obj, "summary", "", is_dict, "an object")
    for k in ("checks", "passed", "failed", "cases", "cases_passed", "cases_failed", "cases_error"):
        _need(summ, k, "summary", lambda v: _is_int(v) and v >= 0, "a non-negative integer")
    _need(summ, "all_passed", "summary", lambda v: isinstance(v, bool), "a boolean")
    cases = _need(obj, "cases", "", lambda v: isinstance(v, list), "a list")
    n_checks = n_passed = 0
    for i, case in enumerate(cases):
        p = f"cases[{i}]"
        if not is_dict(case):
            raise ValueError(f"{p}: expected an object, got {type(case).__name__}")
        _need(case, "name", p, is_str, "a string")
        _need(case, "description", p, is_str, "a string")
        status = _need(case, "status", p, lambda v: v in STATUSES, "one of " + "/".join(STATUSES))
        err = _need(case, "error", p, lambda v: v is None or is_str(v), "a string or null")
        if (status == "error") != (err is not None):
            raise ValueError(f"{p}.error: must be a string exactly when status is 'error'")
        timings = _need(case, "timings", p, is_dict, "an object")
        for k, v in timings.items():
            if not _is_number(v):
                raise ValueError(f"{p}.timings.{k}: expected a number (seconds), got {v!r:.60}")
        _need(case, "settings", p, is_dict, "an object")
        _need(case, "findings", p, lambda v: isinstance(v, list) and all(map(is_str, v)), "a list of strings")
        tables = _need(case, "tables", p, is_dict, "an object")
        for tname, tab in tables.items():
            tp = f"{p}.tables.{tname}"
            if not is_dict(tab):
                raise ValueError(f"{tp}: expected an object with columns and rows")
            _need(tab, "columns", tp, lambda v: isinstance(v, list), "a list")
            _need(tab, "rows", tp, lambda v: isinstance(v, list) and all(isinstance(r, list) for r in v),
                  "a list of lists")
        _need(case, "figures", p, lambda v: isinstance(v, list) and all(map(is_str, v)),
              "a list of relative file names")
        checks = _need(case, "checks", p, lambda v: isinstance(v, list), "a list")
        for j, c in enumerate(checks):
            cp = f"{p}.checks[{j}]"
            if not is_dict(c):
                raise ValueError(f"{cp}: expected an object, got {type(c).__name__}")
            for k in ("id", "quantity", "unit"):
                _need(c, k, cp, is_str, "a string")
            for k in ("reference", "compared"):
                sub = _need(c, k, cp, is_dict, "an object with value and formulation")
                _need(sub, "value", f"{cp}.{k}", _is_number, "a number or 'nan'/'inf'/'-inf'")
                _need(sub, "formulation", f"{cp}.{k}", is_str, "a string")
            _need(c, "error", cp, _is_number, "a number or 'nan'/'inf'/'-inf'")
            _need(c, "error_kind", cp, lambda v: v in ERROR_KINDS, "one of " + "/".join(ERROR_KINDS))
            _need(c, "tolerance", cp, _is_number, "a number or 'nan'/'inf'/'-inf'")
            ok = _need(c, "passed", cp, lambda v: isinstance(v, bool), "a boolean")
            _need(c, "note", cp, is_str, "a string")
            n_checks += 1
            n_passed += ok
        if status == "pass" and not all(c["passed"] for c in checks):
            raise ValueError(f"{p}.status: 'pass' but a check failed")
    for k, v in (("checks", n_checks), ("passed", n_passed), ("failed", n_checks - n_passed),
                 ("cases", len(cases))):
        if summ[k] != v:
            raise ValueError(f"summary.{k}: {summ[k]} does not match the cases ({v})")


def _parse_iso(s: str) -> bool:
    try:
        _dt.datetime.fromisoformat(s.replace("Z", "+00:00"))
    except ValueError:
        return False
    return True


def _dumps(doc: dict) -> str:
    return json.dumps(doc, indent=2, allow_nan=False, ensure_ascii=False) + "\n"


# --------------------------------------------------------------------------- HTML

_CSS = """
body{font-family:system-ui,-apple-system,Segoe UI,Helvetica,Arial,sans-serif;margin:1.5em auto;
max-width:1300px;padding:0 1em;color:#222;line-height:1.35}
h1{margin-bottom:.2em} h2{margin-top:1.6em;border-bottom:1px solid #ccc;padding-bottom:.2em}
.meta{color:#555;font-size:.9em} code{background:#f3f3f3;padding:0 .25em;border-radius:3px}
.badge{display:inline-block;padding:.1em .6em;border-radius:.8em;color:#fff;font-weight:600;
font-size:.85em;vertical-align:middle;margin-right:.3em}
.pass{background:#2e7d32} .fail{background:#c62828} .error{background:#6a1b9a} .neutral{background:#555}
table{border-collapse:collapse;margin:.6em 0;font-size:.88em}
th,td{border:1px solid #ccc;padding:.25em .5em;text-align:left;vertical-align:top}
th{background:#f0f0f0} td.num{text-align:right;font-variant-numeric:tabular-nums;white-space:nowrap}
tr.failrow td{background:#fdecea} tr.failrow td.res{color:#c62828;font-weight:700}
td.res{color:#2e7d32;font-weight:700}
.errorbox{background:#f3e5f5;border-left:4px solid #6a1b9a;padding:.5em .8em;white-space:pre-wrap;
font-family:monospace}
ul.findings li{background:#fff8e1;margin:.2em 0;padding:.2em .5em;border-left:3px solid #f9a825;
list-style:none}
figure{display:inline-block;margin:.5em 1em .5em 0;vertical-align:top}
figure img{max-width:100%;border:1px solid #ddd}
figcaption{font-size:.85em;color:#444;text-align:center}
"""


def _e(s) -> str:
    return html.escape(str(s), quote=True)


def _badge(status: str, text: str | None = None) -> str:
    cls = status if status in STATUSES else "neutral"
    return f'<span class="badge {cls}">{_e(text or status.upper())}</span>'


@dataclasses.dataclass(frozen=True)
class _Styled:
    """A table cell with an explicit CSS class."""
    text: object
    cls: str = ""


def _html_table(columns, rows, num_cols=(), row_classes=None) -> str:
    h = ["<table>", "<tr>" + "".join(f"<th>{_e(c)}</th>" for c in columns) + "</tr>"]
    for i, row in enumerate(rows):
        cls = row_classes[i] if row_classes else ""
        attr = f' class="{cls}"' if cls else ""
        cells = []
        for j, v in enumerate(row):
            ccls = "num" if j in num_cols or isinstance(v, (int, float, np.number)) else ""
            if isinstance(v, _Styled):
                v, ccls = v.text, v.cls
            cells.append(f'<td class="{ccls}">{_e(_cell(v))}</td>' if ccls else f"<td>{_e(_cell(v))}</td>")
        h.append(f"<tr{attr}>" + "".join(cells) + "</tr>")
    h.append("</table>")
    return "\n".join(h)


def _settings_html(settings: dict) -> str:
    if not settings:
        return ""
    rows = [[str(k), json.dumps(json_safe(v), ensure_ascii=False) if not isinstance(v, str) else v]
            for k, v in settings.items()]
    return _html_table(["setting", "value"], rows)


def _render_html(results, doc: dict, figs) -> str:
    s = doc["summary"]
    overall = "pass" if s["all_passed"] else ("error" if s["cases_error"] and not s["cases_failed"] else "fail")
    p = ["<!DOCTYPE html>", '<html lang="en"><head><meta charset="utf-8">',
         '<meta name="viewport" content="width=device-width, initial-scale=1">',
         "<title>masv-verify report</title>", f"<style>{_CSS}</style></head><body>",
         f"<h1>MASV verification report {_badge(overall, 'ALL PASSED' if s['all_passed'] else 'NOT ALL PASSED')}</h1>",
         f'<p class="meta">created {_e(doc["created"])} &middot; command <code>{_e(doc["command"])}</code>'
         f" &middot; schema {_e(doc['schema'])} v{_e(doc['version'])}</p>",
         "<p>"
         f"{_badge('pass', str(s['passed']) + ' checks passed')}"
         f"{_badge('fail' if s['failed'] else 'neutral', str(s['failed']) + ' checks failed')}"
         f"{_badge('pass', str(s['cases_passed']) + ' cases passed')}"
         f"{_badge('fail' if s['cases_failed'] else 'neutral', str(s['cases_failed']) + ' cases failed')}"
         f"{_badge('error' if s['cases_error'] else 'neutral', str(s['cases_error']) + ' cases error')}"
         "</p>",
         f"<p>{_e(_summary_line(s))}</p>"]
    # overview
    over_rows, over_cls = [], []
    for i, case in enumerate(results):
        nfail = sum(not c.passed for c in case.checks)
        total = _total_time(case)
        over_rows.append([_Styled(case.name), _Styled(case.status.upper(), "res"), len(case.checks), nfail,
                          _seconds(total) if total is not None else "-"])
        over_cls.append("" if case.status == "pass" else "failrow")
    if results:
        p.append("<h2>Cases</h2>")
        p.append(_html_table(["case", "status", "checks", "failed", "total time"], over_rows,
                             num_cols=(2, 3, 4), row_classes=over_cls))
    if doc["settings"]:
        p.append("<h3>Run settings</h3>")
        p.append(_settings_html(doc["settings"]))
    for idx, (case, pairs) in enumerate(zip(results, figs)):
        p.append(f'<section id="case-{idx}"><h2>{_badge(case.status)} {_e(case.name)}</h2>')
        if case.description:
            p.append(f"<p>{_e(case.description)}</p>")
        if case.error is not None:
            p.append(f'<div class="errorbox">ERROR: {_e(case.error)}</div>')
        if case.timings:
            p.append('<p class="meta">timings: ' + ", ".join(
                f"{_e(k)} {_e(_seconds(v))}" for k, v in case.timings.items()) + "</p>")
        if case.settings:
            p.append("<h3>Settings</h3>")
            p.append(_settings_html(case.settings))
        if case.findings:
            p.append("<h3>Findings</h3><ul class=\"findings\">"
                     + "".join(f"<li>{_e(f)}</li>" for f in case.findings) + "</ul>")
        if case.checks:
            p.append("<h3>Checks</h3>")
            rows, cls = [], []
            for c in case.checks:
                cells = _check_cells(c)
                rows.append([_Styled(cells[0]), _Styled(cells[1]), _Styled(cells[2]), _Styled(cells[3]),
                             _Styled(cells[4], "num"), _Styled(cells[5], "num"), _Styled(cells[6], "res"),
                             _Styled(c.note)])
                cls.append("" if c.passed else "failrow")
            p.append(_html_table(_CHECK_COLUMNS + ["note"], rows, row_classes=cls))
        for tname, tab in (case.tables or {}).items():
            p.append(f"<h3>{_e(tname)}</h3>")
            p.append(_html_table(tab.get("columns", []), tab.get("rows", [])))
        if pairs:
            p.append("<h3>Figures</h3><div>")
            for fname, rel in pairs:
                src = _e(quote(rel))
                p.append(f'<figure><img src="{src}" alt="{_e(fname)}" loading="lazy">'
                         f"<figcaption>{_e(fname)}</figcaption></figure>")
            p.append("</div>")
        p.append("</section>")
    p.append("</body></html>")
    return "\n".join(p) + "\n"


# --------------------------------------------------------------------------- writing

def _text_report(results, doc) -> str:
    return (f"masv-verify report (schema {doc['schema']} v{doc['version']})\n"
            f"created: {doc['created']}\ncommand: {doc['command']}\n\n"
            + format_table(results, include_tables=True))


def write_report(results: list[CaseResult], out_dir, *, command: str, settings: dict,
                 json_path=None) -> Path:
    """Write the whole report into ``out_dir``, atomically.

    Writes ``results.json``, ``report.html`` (self-contained, images by relative path),
    ``report.txt`` and every figure as ``<case>/<figure>.png`` (dpi 110).  Everything is built in a
    temporary sibling directory which then replaces ``out_dir`` (old one renamed away, new one
    renamed in, old one deleted).  On any failure ``out_dir`` is left exactly as it was and the
    temporary directory is removed.

    Parameters
    ----------
    results : list of CaseResult
    out_dir : path
        Report directory (created with its parents; replaced completely when it exists).
    command, settings
        Recorded in the JSON (see ``results_to_json``).
    json_path : path, optional
        Also write the same JSON there (atomically); the directory swap is undone if this fails.

    Returns
    -------
    Path
        ``out_dir``.
    """
    out_dir = Path(out_dir)
    if out_dir.exists() and not out_dir.is_dir():
        raise NotADirectoryError(f"out_dir: {out_dir} exists and is not a directory")
    parent = out_dir.absolute().parent
    parent.mkdir(parents=True, exist_ok=True)
    doc = results_to_json(results, command=command, settings=settings)
    figs = figure_files(results)
    text = _dumps(doc)

    tmp = Path(tempfile.mkdtemp(prefix=f".{out_dir.name}.", suffix=".tmp", dir=parent))
    old = None
    try:
        for case, pairs in zip(results, figs):
            for fig, (_, rel) in zip(case.figures.values(), pairs):
                dest = tmp / rel
                dest.parent.mkdir(parents=True, exist_ok=True)
                fig.savefig(dest, dpi=FIGURE_DPI, format="png")
        (tmp / "results.json").write_text(text, encoding="utf-8")
        (tmp / "report.txt").write_text(_text_report(results, doc), encoding="utf-8")
        (tmp / "report.html").write_text(_render_html(results, doc, figs), encoding="utf-8")
        os.chmod(tmp, 0o755)                        # mkdtemp makes 0700

        if out_dir.exists():
            old = parent / f".{out_dir.name}.old-{uuid.uuid4().hex[:12]}"
            os.rename(out_dir, old)
        try:
            os.rename(tmp, out_dir)
        except BaseException:
            if old is not None:
                os.rename(old, out_dir)
                old = None
            raise
        if json_path is not None:
            try:
                atomic_write_text(json_path, text)
            except BaseException:
                os.rename(out_dir, tmp)             # undo the swap
                if old is not None:
                    os.rename(old, out_dir)
                    old = None
                raise
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            shutil.rmtree(tmp)
        raise
    if old is not None:
        shutil.rmtree(old, ignore_errors=True)
    return out_dir
