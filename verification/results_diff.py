"""``masv diff A B``: what changed between two results.json files, for regression reviews.

Cases are matched by name; checks by (case, id, quantity, signals), repeated keys in run order.
Reported: cases added / removed / whose status changed; checks added / removed / that flipped
pass <-> fail; checks whose tolerance changed; reference or compared values and errors that moved
by more than ``rel_tol`` of the check's tolerance (in the error's units: a relative check with
tolerance 0.5 % and ``rel_tol`` 0.1 reports a value that moved by more than 0.05 % of its
reference); findings added / removed (by text and severity).  Timings, ``created``, the command and
provenance are not compared.

Both files must be "masv-verify" documents: version 2 is validated against the shipped schema;
version 1 (before findings had severities) is read with its findings as "info" (or "critical" when
they start with "UNSTABLE") and checks without signals.
"""
from __future__ import annotations

import json
import math
from collections import defaultdict
from pathlib import Path

from masv.validation import ValidationError

from .report.formatting import sig
from .report.results_json import SCHEMA_NAME, SCHEMA_VERSION, validate_results_json


def _num(v) -> float:
    if isinstance(v, str):
        return {"nan": math.nan, "inf": math.inf, "-inf": -math.inf}.get(v, math.nan)
    return float(v)


def _v1_to_v2(doc: dict, field: str) -> dict:
    """Read a version-1 document as version 2 (findings as objects, checks with empty signals)."""
    try:
        cases = []
        for c in doc["cases"]:
            c = dict(c)
            c["findings"] = [{"text": str(f), "check_id": "",
                              "severity": "critical" if str(f).lstrip().upper().startswith("UNSTABLE") else "info"}
                             for f in c.get("findings", [])]
            c["checks"] = [dict(k, signals=k.get("signals", [])) for k in c["checks"]]
            for k in c["checks"]:
                k["id"], k["quantity"], k["passed"] = str(k["id"]), str(k["quantity"]), bool(k["passed"])
                k["error_kind"], k["unit"] = str(k["error_kind"]), str(k.get("unit", ""))
                _num(k["error"]), _num(k["tolerance"]), _num(k["reference"]["value"]), _num(k["compared"]["value"])
            c["name"], c["status"] = str(c["name"]), str(c["status"])
            cases.append(c)
    except (KeyError, TypeError, ValueError, AttributeError) as exc:
        raise ValidationError(field, f"not a valid masv-verify version-1 document ({type(exc).__name__}: {exc})") from exc
    return dict(doc, cases=cases)


def load_results(path, field: str) -> dict:
    """Read and validate one results.json; ``field`` ("A"/"B") names it in errors."""
    p = Path(path)
    try:
        raw = p.read_bytes()
    except IsADirectoryError:
        raise ValidationError(field, f"{p} is a directory; expected a results.json file "
                                     f"(e.g. {p / 'results.json'})") from None
    except OSError as exc:
        raise ValidationError(field, f"cannot read {p} ({exc.strerror})") from exc
    try:
        doc = json.loads(raw.decode("utf-8-sig"))
    except (UnicodeDecodeError, ValueError) as exc:
        raise ValidationError(field, f"{p} is not a JSON file ({exc}); expected a masv results.json") from exc
    if not isinstance(doc, dict) or doc.get("schema") != SCHEMA_NAME:
        raise ValidationError(field, f"{p} is not a masv results.json (expected \"schema\": \"{SCHEMA_NAME}\")")
    version = doc.get("version")
    if version == 1:
        return _v1_to_v2(doc, field)
    if version != SCHEMA_VERSION:
        raise ValidationError(field, f"{p} has schema version {version!r}; this masv reads versions 1 and "
                                     f"{SCHEMA_VERSION}")
    try:
        validate_results_json(doc)
    except ValueError as exc:
        raise ValidationError(field, f"{p} is not a valid masv-verify document: {exc}") from exc
    return doc


def _check_key(case: str, c: dict, with_signals: bool = True) -> tuple:
    return (case, c["id"], c["quantity"], tuple(c.get("signals", [])) if with_signals else ())


def _keyed_checks(doc: dict, with_signals: bool = True) -> dict:
    """Checks by (case, id, quantity, signals, occurrence); without signals when either document
    is version 1 (it has none), so a version-1 run is compared with a version-2 run check by check."""
    out, seen = {}, defaultdict(int)
    for case in doc["cases"]:
        for c in case["checks"]:
            k = _check_key(case["name"], c, with_signals)
            out[k + (seen[k],)] = c
            seen[k] += 1
    return out


def _label(key: tuple) -> dict:
    case, vid, quantity, signals, n = key
    return {"case": case, "id": vid, "quantity": quantity, "signals": list(signals), "occurrence": n}


def _moved(a: float, b: float, threshold: float) -> bool:
    if math.isnan(a) and math.isnan(b):
        return False
    if math.isnan(a) or math.isnan(b) or math.isinf(a) or math.isinf(b):
        return a != b
    return abs(b - a) > threshold


def _check_moves(ca: dict, cb: dict, rel_tol: float) -> list[dict]:
    """Values and errors of one check that moved by more than ``rel_tol`` of its tolerance."""
    tol = _num(ca["tolerance"])
    kind = ca["error_kind"]
    out = []
    if not math.isfinite(tol) or kind == "flag":
        return out
    ea, eb = _num(ca["error"]), _num(cb["error"])
    if _moved(ea, eb, rel_tol * tol):
        out.append({"field": "error", "a": ca["error"], "b": cb["error"], "threshold": rel_tol * tol})
    for f in ("reference", "compared"):
        va, vb = _num(ca[f]["value"]), _num(cb[f]["value"])
        if kind == "relative":
            scale = abs(_num(ca["reference"]["value"]))
            thr = rel_tol * tol * scale if math.isfinite(scale) and scale > 0 else math.nan
        elif kind == "absolute":
            thr = rel_tol * tol
        else:
            thr = math.nan                         # dB / deg / ratio: values are not in the error's units
        if math.isnan(thr):
            continue
        if _moved(va, vb, thr):
            out.append({"field": f"{f}.value", "a": ca[f]["value"], "b": cb[f]["value"], "threshold": thr})
    return out


def diff_documents(a: dict, b: dict, rel_tol: float = 0.1) -> dict:
    """The differences between two (validated) documents; ``changed`` is whether there are any."""
    if not (isinstance(rel_tol, (int, float)) and math.isfinite(rel_tol) and rel_tol >= 0):
        raise ValidationError("--rel-tol", f"expected a finite fraction >= 0, got {rel_tol!r}")
    ca = {c["name"]: c for c in a["cases"]}
    cb = {c["name"]: c for c in b["cases"]}
    out = {
        "rel_tol": rel_tol,
        "cases_added": [n for n in cb if n not in ca],
        "cases_removed": [n for n in ca if n not in cb],
        "status_changed": [{"case": n, "a": ca[n]["status"], "b": cb[n]["status"]}
                           for n in ca if n in cb and ca[n]["status"] != cb[n]["status"]],
        "checks_added": [], "checks_removed": [], "flipped": [], "tolerance_changed": [], "moved": [],
        "findings_added": [], "findings_removed": [],
    }
    with_signals = a.get("version") != 1 and b.get("version") != 1
    ka, kb = _keyed_checks(a, with_signals), _keyed_checks(b, with_signals)
    both_cases = set(ca) & set(cb)
    for k, c in kb.items():
        if k not in ka and k[0] in both_cases:
            out["checks_added"].append(dict(_label(k), passed=c["passed"]))
    for k, c in ka.items():
        if k not in kb and k[0] in both_cases:
            out["checks_removed"].append(dict(_label(k), passed=c["passed"]))
    for k, x in ka.items():
        y = kb.get(k)
        if y is None:
            continue
        if x["passed"] != y["passed"]:
            out["flipped"].append(dict(_label(k), a="pass" if x["passed"] else "fail",
                                       b="pass" if y["passed"] else "fail", error_a=x["error"], error_b=y["error"],
                                       tolerance=y["tolerance"], error_kind=y["error_kind"]))
        if x["tolerance"] != y["tolerance"] or x["error_kind"] != y["error_kind"]:
            out["tolerance_changed"].append(dict(_label(k), a=x["tolerance"], b=y["tolerance"],
                                                 kind_a=x["error_kind"], kind_b=y["error_kind"]))
            continue
        moves = _check_moves(x, y, rel_tol)
        if moves:
            out["moved"].append(dict(_label(k), error_kind=x["error_kind"], tolerance=x["tolerance"],
                                     unit=x.get("unit", ""), changes=moves))
    for n in sorted(both_cases, key=list(ca).index):
        fa = [(f["severity"], f["text"]) for f in ca[n]["findings"]]
        fb = [(f["severity"], f["text"]) for f in cb[n]["findings"]]
        out["findings_added"] += [{"case": n, "severity": s, "text": t} for s, t in fb if (s, t) not in fa]
        out["findings_removed"] += [{"case": n, "severity": s, "text": t} for s, t in fa if (s, t) not in fb]
    out["changed"] = any(out[k] for k in out if k not in ("rel_tol",))
    return out


def diff_files(path_a, path_b, rel_tol: float = 0.1) -> dict:
    """``diff_documents`` of two results.json files (``ValidationError`` A/B for bad input)."""
    if not (isinstance(rel_tol, (int, float)) and math.isfinite(rel_tol) and rel_tol >= 0):
        raise ValidationError("--rel-tol", f"expected a finite fraction >= 0, got {rel_tol!r}")
    a = load_results(path_a, "A")
    b = load_results(path_b, "B")
    d = diff_documents(a, b, rel_tol)
    d["a"], d["b"] = str(path_a), str(path_b)
    return d


def _name(c: dict) -> str:
    s = f"{c['case']}: {c['id']} {c['quantity']}"
    if c["signals"]:
        s += " [" + " / ".join(c["signals"]) + "]"
    return s + (f" (#{c['occurrence'] + 1})" if c["occurrence"] else "")


def _v(x) -> str:
    return sig(_num(x), 6) if not isinstance(x, str) or x in ("nan", "inf", "-inf") else x


def format_diff(d: dict) -> str:
    """The differences as text, one line each, most important first."""
    lines = [f"masv diff {d.get('a', 'A')} -> {d.get('b', 'B')} (moves beyond {d['rel_tol']:g} of the tolerance)"]
    for n in d["cases_removed"]:
        lines.append(f"  case removed: {n}")
    for n in d["cases_added"]:
        lines.append(f"  case added: {n}")
    for s in d["status_changed"]:
        lines.append(f"  case {s['case']}: status {s['a']} -> {s['b']}")
    for c in d["flipped"]:
        lines.append(f"  FLIPPED {c['a'].upper()} -> {c['b'].upper()}: {_name(c)}: error {_v(c['error_a'])} -> "
                     f"{_v(c['error_b'])} (tolerance {_v(c['tolerance'])}, {c['error_kind']})")
    for c in d["checks_removed"]:
        lines.append(f"  check removed: {_name(c)}")
    for c in d["checks_added"]:
        lines.append(f"  check added: {_name(c)} ({'pass' if c['passed'] else 'FAIL'})")
    for c in d["tolerance_changed"]:
        lines.append(f"  tolerance changed: {_name(c)}: {_v(c['a'])} {c['kind_a']} -> {_v(c['b'])} {c['kind_b']}")
    for c in d["moved"]:
        parts = ", ".join(f"{m['field']} {_v(m['a'])} -> {_v(m['b'])}" for m in c["changes"])
        lines.append(f"  moved: {_name(c)}: {parts} (tolerance {_v(c['tolerance'])} {c['error_kind']})")
    for f in d["findings_removed"]:
        lines.append(f"  finding removed ({f['case']}, {f['severity']}): {f['text']}")
    for f in d["findings_added"]:
        lines.append(f"  finding added ({f['case']}, {f['severity']}): {f['text']}")
    lines.append("no changes beyond the threshold" if not d["changed"] else
                 f"{len(d['flipped'])} flipped, {len(d['moved'])} moved, "
                 f"{len(d['checks_added'])} added, {len(d['checks_removed'])} removed checks; "
                 f"{len(d['cases_added'])} added, {len(d['cases_removed'])} removed, "
                 f"{len(d['status_changed'])} status-changed cases; "
                 f"{len(d['findings_added'])} added, {len(d['findings_removed'])} removed findings")
    return "\n".join(lines) + "\n"
