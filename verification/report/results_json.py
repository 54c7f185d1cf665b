"""A verification run as a "masv-verify" JSON document (version 2), and its validation.

The document is described for people in ``verification/SCHEMA.md`` and for machines in the
shipped JSON Schema ``verification/schema/masv-verify.schema.json`` (Draft 2020-12), which
``validate_results_json`` applies with ``jsonschema`` before the consistency rules a schema cannot
state (counts, status against error).

``json_safe`` is the project's one JSON sanitiser (the command line uses it too): non-finite
numbers become the strings "nan"/"inf"/"-inf", so every file is strict JSON.
"""
from __future__ import annotations

import dataclasses
import datetime as _dt
import enum
import functools
import importlib.resources
import json
import math
from pathlib import PurePath

import numpy as np

from ..checks import CaseResult
from .formatting import as_finding, figure_files, summary
from .provenance import run_provenance

SCHEMA_NAME = "masv-verify"
SCHEMA_VERSION = 2
STATUSES = ("pass", "fail", "error")
SCHEMA_RESOURCE = "schema/masv-verify.schema.json"


# --------------------------------------------------------------------------- sanitiser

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


def dumps(obj, *, ensure_ascii: bool = True) -> str:
    """Strict JSON text of ``obj`` (through ``json_safe``), indented by 2."""
    return json.dumps(json_safe(obj), indent=2, allow_nan=False, ensure_ascii=ensure_ascii)


def document_text(doc: dict) -> str:
    """The exact bytes of ``results.json`` (UTF-8, key order as built, trailing newline)."""
    return json.dumps(doc, indent=2, allow_nan=False, ensure_ascii=False) + "\n"


# --------------------------------------------------------------------------- document

def created_now() -> str:
    return _dt.datetime.now(_dt.timezone.utc).replace(microsecond=0).isoformat().replace("+00:00", "Z")


def results_to_json(results: list[CaseResult], *, command: str, settings: dict, provenance: dict | None = None,
                    created: str | None = None) -> dict:
    """The run as a "masv-verify" version-2 document (see SCHEMA.md).

    ``provenance`` defaults to ``provenance.run_provenance()``; ``created`` to now (UTC).  Returns
    plain JSON values only (no NaN), so ``json.dumps(..., allow_nan=False)`` succeeds.
    """
    figs = figure_files(results)
    cases = []
    for case, pairs in zip(results, figs):
        fig_checks = {rel: str(case.figure_checks[name]) for name, rel in pairs
                      if (case.figure_checks or {}).get(name)}
        cases.append({
            "name": str(case.name),
            "description": str(case.description or ""),
            "status": case.status,
            "error": None if case.error is None else str(case.error),
            "timings": json_safe(dict(case.timings or {})),
            "settings": json_safe(dict(case.settings or {})),
            "provenance": json_safe(dict(case.provenance or {})),
            "findings": [as_finding(f).as_dict() for f in (case.findings or [])],
            "tables": json_safe(dict(case.tables or {})),
            "figures": [rel for _, rel in pairs],
            "figure_checks": fig_checks,
            "checks": [json_safe(c.as_dict()) for c in case.checks],
        })
    return {
        "schema": SCHEMA_NAME,
        "version": SCHEMA_VERSION,
        "created": created or created_now(),
        "command": str(command),
        "settings": json_safe(dict(settings or {})),
        "provenance": json_safe(run_provenance() if provenance is None else provenance),
        "summary": summary(results),
        "cases": cases,
    }


# --------------------------------------------------------------------------- validation

@functools.lru_cache(maxsize=1)
def load_schema() -> dict:
    """The shipped JSON Schema of the document (Draft 2020-12)."""
    text = importlib.resources.files("verification").joinpath(SCHEMA_RESOURCE).read_text(encoding="utf-8")
    return json.loads(text)


@functools.lru_cache(maxsize=1)
def _validator():
    import jsonschema

    schema = load_schema()
    jsonschema.Draft202012Validator.check_schema(schema)
    return jsonschema.Draft202012Validator(schema)


def _where(path) -> str:
    out = ""
    for k in path:
        out += f"[{k}]" if isinstance(k, int) else (f".{k}" if out else str(k))
    return out


def _resolve(schema: dict) -> dict:
    ref = schema.get("$ref", "")
    if ref.startswith("#/$defs/"):
        return load_schema()["$defs"][ref[len("#/$defs/"):]]
    return schema


def _expected(schema: dict) -> str:
    s = _resolve(schema)
    if "description" in s:
        return s["description"]
    if "type" in s:
        return f"a {s['type']}"
    return "a valid value"


def _message(err) -> str:
    path = list(err.absolute_path)
    if err.validator == "required":
        missing = next(k for k in err.validator_value if k not in err.instance)
        sub = err.schema.get("properties", {}).get(missing, {})
        return f"{_where(path + [missing])}: missing field (expected {_expected(sub)})"
    where = _where(path) or "document"
    if err.validator == "additionalProperties":
        return f"{where}: {err.message}"
    v = err.instance
    return f"{where}: expected {_expected(err.schema)}, got {type(v).__name__} {v!r:.60}"


def validate_results_json(obj) -> None:
    """Check that ``obj`` (parsed JSON) is a valid "masv-verify" version-2 document.

    The shipped JSON Schema first (``jsonschema``), then the consistency rules.

    Raises
    ------
    ValueError
        Naming the first missing or ill-typed field as a dotted path, e.g.
        ``"cases[0].checks[2].tolerance: missing field (expected a number or 'nan'/'inf'/'-inf')"``.
    """
    if not isinstance(obj, dict):
        raise ValueError(f"document: expected a JSON object, got {type(obj).__name__}")
    errors = list(_validator().iter_errors(obj))
    if errors:
        # the shallowest error first: a missing or wrong top-level field explains the rest
        raise ValueError(_message(min(errors, key=lambda e: len(e.absolute_path))))
    if not _parse_iso(obj["created"]):
        raise ValueError(f"created: expected an ISO 8601 UTC time string, got {obj['created']!r:.60}")
    summ, cases = obj["summary"], obj["cases"]
    n_checks = n_passed = n_crit = 0
    for i, case in enumerate(cases):
        p = f"cases[{i}]"
        if (case["status"] == "error") != (case["error"] is not None):
            raise ValueError(f"{p}.error: must be a string exactly when status is 'error'")
        if case["status"] == "pass" and not all(c["passed"] for c in case["checks"]):
            raise ValueError(f"{p}.status: 'pass' but a check failed")
        for rel in case["figure_checks"]:
            if rel not in case["figures"]:
                raise ValueError(f"{p}.figure_checks: {rel!r} is not one of the case's figures")
        n_checks += len(case["checks"])
        n_passed += sum(c["passed"] for c in case["checks"])
        n_crit += sum(f["severity"] == "critical" for f in case["findings"])
    statuses = [c["status"] for c in cases]
    for k, v in (("checks", n_checks), ("passed", n_passed), ("failed", n_checks - n_passed),
                 ("cases", len(cases)), ("cases_passed", statuses.count("pass")),
                 ("cases_failed", statuses.count("fail")), ("cases_error", statuses.count("error")),
                 ("critical_findings", n_crit), ("all_passed", all(s == "pass" for s in statuses))):
        if summ[k] != v:
            raise ValueError(f"summary.{k}: {summ[k]} does not match the cases ({v})")


def _parse_iso(s: str) -> bool:
    try:
        _dt.datetime.fromisoformat(s.replace("Z", "+00:00"))
    except ValueError:
        return False
    return True
