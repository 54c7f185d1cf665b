"""Reports: terminal table, masv-verify JSON v2 (strict, schema-validated), HTML/PNG directory written atomically."""
from __future__ import annotations

import copy
import json
import math
from pathlib import Path

import numpy as np
import pytest
from matplotlib.figure import Figure

from masv.validation import ValidationError
from verification.checks import CaseResult, absolute_check, bound_check, flag_check, relative_check
from verification.report import (figure_files, format_table, results_to_json, validate_results_json,
                                 write_report)


def _figure(title="bode"):
    fig = Figure(figsize=(3, 2))
    ax = fig.add_subplot()
    ax.plot([1, 10, 100], [0, -3, -20])
    ax.set_title(title)
    return fig


class _BrokenFigure:
    def savefig(self, *args, **kwargs):
        raise RuntimeError("disk on fire")


def _results(broken=False):
    ok_case = CaseResult(
        name="V6 open-loop", description="open-loop eigenfrequencies <html> & co",
        checks=[
            relative_check("V6", "load resonance", "Hz", 9.50123, "full FEM", 9.50150, "Exudyn", 0.005),
            absolute_check("V5", "attach point a_x", "m", 1.25, "Pinocchio", 1.25 + 1.2e-10, "FEM geometry", 1e-9),
            bound_check("V8", "Bode magnitude x_a/i_c", "dB", 0.13, "dB", 0.5, "MASV", "Exudyn linearised"),
        ],
        figures={"bode": _figure()} if not broken else {"bode": _figure(), "nichols": _BrokenFigure(),
                                                        "step": _figure("step")},
        tables={"geometry": {"columns": ["point", "x [m]", "y [m]"], "rows": [["a", 1.25, 0.5], ["b", math.nan, 0.0]]}},
        timings={"build": 1.5, "solve": 2.0}, settings={"f_c": 200.0, "n_modes": 12},
    )
    fail_case = CaseResult(
        name="V10 convergence",
        checks=[
            relative_check("V6", "pendulum mode 1 frequency", "Hz", 9.50, "full FEM", 9.41, "MASV", 0.005,
                           note="paired by MAC"),
            flag_check("V10", "monotone convergence", False, "with residual", "without residual",
                       note="f_c = 200 Hz is worse than 150 Hz"),
        ],
        findings=["closed loop unstable for gain x2"],
        figures={"convergence": _figure("conv")},
    )
    err_case = CaseResult(name="V9 step", error="Exudyn solver diverged at t = 0.3 s")
    return [ok_case, fail_case, err_case]


# ----------------------------------------------------------------------------- text table

def test_table_shows_values_errors_and_verdicts():
    txt = format_table(_results())
    assert "PASS" in txt and "FAIL" in txt
    # both values with their formulations; frequency with 6 significant digits
    assert "9.50123 Hz (full FEM)" in txt and "9.5015 (Exudyn)" in txt
    # error kinds: relative in %, absolute with unit, dB, flag
    rel = abs(9.5015 - 9.50123) / 9.50123 * 100
    assert f"{rel:.2g} %" in txt
    assert "0.95 %" in txt                       # |9.41 - 9.50| / 9.50 = 0.947 %
    assert "1.2e-10 m" in txt and "0.13 dB" in txt and " NO " in txt
    assert "<= 0.5 %" in txt and "<= 1e-9 m" in txt
    # case headers with status and total time, findings, errors, notes of failing checks
    assert "== V6 open-loop [PASS]" in txt and "total 3.5 s" in txt
    assert "== V10 convergence [FAIL]" in txt and "== V9 step [ERROR]" in txt
    assert "FINDING: closed loop unstable for gain x2" in txt
    assert "ERROR: Exudyn solver diverged" in txt
    assert "note: paired by MAC" in txt
    last = txt.strip().splitlines()[-1]
    assert last.startswith("5 checks: 3 passed, 2 failed; cases: 1 passed, 1 failed, 1 error")


def test_table_rows_are_fixed_width():
    txt = format_table(_results()[:1])
    rows = [l for l in txt.splitlines() if l.startswith("  V")]
    assert len(rows) == 3
    bars = {tuple(i for i, ch in enumerate(r) if ch == "|") for r in rows}
    assert len(bars) == 1                        # columns aligned


# ----------------------------------------------------------------------------- JSON

def test_json_round_trip_is_strict_and_valid():
    res = _results()
    doc = results_to_json(res, command="masv verify --all", settings={"cutoff": 200.0, "tol": math.inf})
    text = json.dumps(doc, allow_nan=False)       # would raise on NaN/inf floats
    back = json.loads(text)
    validate_results_json(back)
    assert back["schema"] == "masv-verify" and back["version"] == 2
    assert back["created"].endswith("Z")
    assert back["summary"] == {"checks": 5, "passed": 3, "failed": 2, "cases": 3, "cases_passed": 1,
                               "cases_failed": 1, "cases_error": 1, "all_passed": False, "critical_findings": 0}
    # v2: findings are objects, checks carry their signals, cases and the run carry provenance
    assert back["cases"][1]["findings"] == [{"text": "closed loop unstable for gain x2", "severity": "info",
                                             "check_id": ""}]
    assert all(c["signals"] == [] for case in back["cases"] for c in case["checks"])
    assert back["cases"][0]["provenance"] == {}
    assert back["provenance"]["packages"]["numpy"] == np.__version__
    assert [c["status"] for c in back["cases"]] == ["pass", "fail", "error"]
    assert back["cases"][2]["error"].startswith("Exudyn solver diverged")
    assert back["cases"][0]["figures"] == ["V6_open-loop/bode.png"]
    assert back["cases"][0]["checks"][0]["reference"] == {"value": 9.50123, "formulation": "full FEM"}
    assert back["settings"]["tol"] == "inf"


def test_nan_and_inf_serialise_as_strings():
    nan_case = CaseResult("nan case", checks=[
        bound_check("V8", "phase difference", "deg", math.nan, "deg", 3.0, "MASV", "Exudyn"),
        relative_check("V7", "K_L", "N/m", 0.0, "Eq. 52", 1.0, "Exudyn", 0.005),   # error inf
    ], timings={"total": math.nan}, settings={"arr": [1.0, math.nan, -math.inf]})
    doc = results_to_json([nan_case], command="x", settings={})
    back = json.loads(json.dumps(doc, allow_nan=False))
    validate_results_json(back)
    c0, c1 = back["cases"][0]["checks"]
    assert c0["error"] == "nan" and c0["reference"]["value"] == "nan" and c0["passed"] is False
    assert c1["error"] == "inf" and c1["passed"] is False
    assert back["cases"][0]["settings"]["arr"] == [1.0, "nan", "-inf"]
    assert back["cases"][0]["timings"]["total"] == "nan"


@pytest.mark.parametrize("path, field", [
    (("schema",), "schema"),
    (("summary", "cases_error"), "summary.cases_error"),
    (("cases", 0, "status"), "cases[0].status"),
    (("cases", 1, "checks", 0, "tolerance"), "cases[1].checks[0].tolerance"),
    (("cases", 0, "checks", 2, "reference", "formulation"), "cases[0].checks[2].reference.formulation"),
])
def test_validate_rejects_missing_field_naming_it(path, field):
    doc = json.loads(json.dumps(results_to_json(_results(), command="c", settings={})))
    bad = copy.deepcopy(doc)
    node = bad
    for k in path[:-1]:
        node = node[k]
    del node[path[-1]]
    with pytest.raises(ValueError, match=r"^" + field.replace("[", r"\[").replace("]", r"\]") + ": missing"):
        validate_results_json(bad)


def test_validate_rejects_ill_typed_and_inconsistent():
    doc = json.loads(json.dumps(results_to_json(_results(), command="c", settings={})))
    bad = copy.deepcopy(doc)
    bad["cases"][0]["checks"][0]["passed"] = "yes"
    with pytest.raises(ValueError, match=r"cases\[0\]\.checks\[0\]\.passed: expected a boolean"):
        validate_results_json(bad)
    bad = copy.deepcopy(doc)
    bad["cases"][0]["checks"][0]["error"] = None
    with pytest.raises(ValueError, match=r"cases\[0\]\.checks\[0\]\.error"):
        validate_results_json(bad)
    bad = copy.deepcopy(doc)
    bad["summary"]["passed"] += 1
    with pytest.raises(ValueError, match=r"summary\.passed"):
        validate_results_json(bad)
    with pytest.raises(ValueError, match="document"):
        validate_results_json([])


def test_figure_names_are_safe_and_unique():
    a = CaseResult("case/1", figures={"a b": None, "a?b": None})
    b = CaseResult("case 1", figures={"x": None})
    paths = [rel for pairs in figure_files([a, b]) for _, rel in pairs]
    assert len(set(paths)) == 3
    assert all(p.count("/") == 1 and p.endswith(".png") and " " not in p and "?" not in p for p in paths)
    assert len({p.split("/")[0] for p in paths}) == 2          # the two cases get distinct folders


# ----------------------------------------------------------------------------- report directory

def _snapshot(d: Path) -> dict:
    return {str(p.relative_to(d)): (p.read_bytes() if p.is_file() else None) for p in sorted(d.rglob("*"))}


def test_write_report_creates_files(tmp_path):
    res = _results()
    json_path = tmp_path / "elsewhere" / "run.json"
    out = write_report(res, tmp_path / "rep", command="masv verify", settings={"a": 1}, json_path=json_path)
    assert out == tmp_path / "rep"
    for name in ("results.json", "report.html", "report.txt", "V6_open-loop/bode.png",
                 "V10_convergence/convergence.png"):
        assert (out / name).is_file(), name
    assert (out / "V6_open-loop/bode.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    doc = json.loads((out / "results.json").read_text())
    validate_results_json(doc)
    assert json.loads(json_path.read_text()) == doc
    for case in doc["cases"]:
        for rel in case["figures"]:
            assert (out / rel).is_file()
    html = (out / "report.html").read_text()
    assert html.startswith("<!DOCTYPE html>")
    assert "&lt;html&gt; &amp; co" in html and "<html> & co" not in html      # escaped
    assert 'src="data:image/png;base64,' in html                            # figures embedded
    assert "http://" not in html and "https://" not in html                  # self-contained
    assert 'class="failrow"' in html and "geometry" in html and "Exudyn solver diverged" in html
    assert "PASS" in (out / "report.txt").read_text()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["elsewhere", "rep"]  # no temp dirs


def test_failure_midway_leaves_existing_report_untouched(tmp_path):
    out = tmp_path / "rep"
    write_report(_results()[1:2], out, command="old", settings={})      # a report this tool wrote
    before = _snapshot(out)
    json_path = tmp_path / "run.json"
    old_json = '{"schema": "masv-verify", "version": 2, "cases": []}'     # an earlier run's --json
    json_path.write_text(old_json)
    with pytest.raises(RuntimeError, match="disk on fire"):
        write_report(_results(broken=True), out, command="c", settings={}, json_path=json_path)
    assert _snapshot(out) == before
    assert json_path.read_text() == old_json
    assert sorted(p.name for p in tmp_path.iterdir()) == ["rep", "run.json"]


def test_json_path_that_is_a_directory_is_refused_before_writing(tmp_path):
    out = tmp_path / "rep"
    write_report(_results()[1:2], out, command="old", settings={})
    before = _snapshot(out)
    json_path = tmp_path / "is_a_dir"
    (json_path / "x").mkdir(parents=True)
    with pytest.raises(ValidationError, match=r"^--json: .*is a directory"):
        write_report(_results()[:1], out, command="c", settings={}, json_path=json_path)
    assert _snapshot(out) == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["is_a_dir", "rep"]
    assert [p.name for p in json_path.iterdir()] == ["x"]


def test_failing_json_write_keeps_the_finished_report(tmp_path, monkeypatch):
    """The JSON fails after publication (here: its folder disappears): the new report stays."""
    import verification.report.publish as publish

    out = tmp_path / "rep"
    write_report(_results()[1:2], out, command="old", settings={})
    real = publish.atomic_write_text

    def failing(path, text):
        if Path(path).name == "run.json":
            raise PermissionError(13, "Permission denied")
        return real(path, text)

    monkeypatch.setattr(publish, "atomic_write_text", failing)
    with pytest.raises(ValidationError, match=r"^--json: cannot write .*run.json.*report in .* is complete"):
        write_report(_results()[:1], out, command="new", settings={}, json_path=tmp_path / "run.json")
    doc = json.loads((out / "results.json").read_text())
    validate_results_json(doc)
    assert doc["command"] == "new"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["rep"]


def test_failure_without_existing_dir_leaves_nothing(tmp_path):
    with pytest.raises(RuntimeError):
        write_report(_results(broken=True), tmp_path / "rep", command="c", settings={})
    assert list(tmp_path.iterdir()) == []                    # rendering fails before anything is written


def test_success_replaces_existing_dir_completely(tmp_path):
    out = tmp_path / "rep"
    write_report(_results()[1:2], out, command="old", settings={})    # V10_convergence/convergence.png
    assert (out / "V10_convergence" / "convergence.png").is_file()
    write_report(_results()[:1], out, command="c", settings={})
    assert not (out / "V10_convergence").exists()
    names = sorted(str(p.relative_to(out)) for p in out.rglob("*"))
    assert names == [".masv-report", "V6_open-loop", "V6_open-loop/bode.png", "report.html", "report.txt",
                     "results.json"]
    validate_results_json(json.loads((out / "results.json").read_text()))
    assert sorted(p.name for p in tmp_path.iterdir()) == ["rep"]


def test_previous_version_report_without_marker_is_replaced(tmp_path):
    """A report directory written before the marker existed is recognised and replaced."""
    out = tmp_path / "rep"
    (out / "stale_case").mkdir(parents=True)
    (out / "stale_case" / "old.png").write_bytes(b"old")
    (out / "results.json").write_text('{"schema": "masv-verify", "version": 1}')
    (out / "report.html").write_text("<!DOCTYPE html>")
    write_report(_results()[:1], out, command="c", settings={})
    assert not (out / "stale_case").exists() and (out / "V6_open-loop" / "bode.png").is_file()


def test_out_dir_that_is_a_file_is_refused(tmp_path):
    f = tmp_path / "rep"
    f.write_text("not a dir")
    with pytest.raises(ValidationError, match=r"^--out: .*not a directory"):
        write_report(_results()[:1], f, command="c", settings={})
    assert f.read_text() == "not a dir"


# ----------------------------------------------------------------------------- provenance, determinism

def test_provenance_records_versions_and_source_revision_without_importing_heavy_packages():
    import subprocess
    import sys

    root = Path(__file__).resolve().parents[1]
    code = ("import json, sys; from verification.report.provenance import run_provenance; p = run_provenance(); "
            "heavy = [m for m in ('exudyn', 'ngsolve', 'pinocchio', 'trimesh', 'control', 'scipy', 'matplotlib') "
            "if m in sys.modules]; print(json.dumps({'p': p, 'heavy': heavy}))")
    out = json.loads(subprocess.run([sys.executable, "-c", code], cwd=root, capture_output=True, text=True,
                                    check=True, env={**__import__("os").environ, "PYTHONPATH": str(root)}).stdout)
    assert out["heavy"] == []
    p = out["p"]
    import importlib.metadata as md
    for name in ("numpy", "scipy", "control", "exudyn", "pin", "ngsolve", "trimesh", "matplotlib", "jinja2",
                 "jsonschema"):
        assert p["packages"][name] == md.version(name)
    assert ("slycot" in p["packages"]) == (__import__("importlib.util").util.find_spec("slycot") is not None)
    import tomllib
    assert p["project"] == "masv-xverify"
    assert p["project_version"] == tomllib.loads((root / "pyproject.toml").read_text())["project"]["version"]
    git = subprocess.run(["git", "-C", str(root), "rev-parse", "HEAD"], capture_output=True, text=True)
    top = subprocess.run(["git", "-C", str(root), "rev-parse", "--show-toplevel"], capture_output=True, text=True)
    if git.returncode == 0 and Path(top.stdout.strip()).resolve() == root:
        assert p["source_revision"] == git.stdout.strip() and isinstance(p["source_dirty"], bool)
    else:
        assert p["source_revision"] == "unknown" and p["source_dirty"] is None
    assert p["python"].count(".") == 2 and p["platform"]


def test_case_provenance_and_signals_reach_json_and_html(tmp_path):
    r = CaseResult("prov", checks=[bound_check("V8", "Bode x_a/i_c", "dB", 0.1, "dB", 0.5, "MASV", "Exudyn",
                                               signals=("x_a[E1-pitch]", "i_c[E1-pitch]"))],
                   provenance={"config_sha256": "a" * 64, "mesh_sha256": "b" * 64})
    r.add_figure("bode", _figure(), "V8")
    out = write_report([r], tmp_path / "rep", command="c", settings={})
    doc = json.loads((out / "results.json").read_text())
    case = doc["cases"][0]
    assert case["provenance"] == {"config_sha256": "a" * 64, "mesh_sha256": "b" * 64}
    assert case["checks"][0]["signals"] == ["x_a[E1-pitch]", "i_c[E1-pitch]"]
    assert case["figure_checks"] == {"prov/bode.png": "V8"}
    html = (out / "report.html").read_text()
    assert "a" * 64 in html and doc["provenance"]["packages"]["numpy"] in html
    assert html.index("<details") < html.index("a" * 64)              # folded away


def test_identical_runs_give_byte_identical_results_json_apart_from_created_and_timings():
    from verification.cases import load_case
    from verification.report import document_text
    from verification.runner import run_case

    texts = []
    for _ in range(2):
        r = run_case(load_case("rs25-simplex"))
        assert r.timings
        r.timings = {}
        texts.append(document_text(results_to_json([r], command="masv verify", settings={"quick": False},
                                                   created="2026-01-01T00:00:00Z")))
    assert texts[0] == texts[1]


def test_critical_findings_set_the_verdict():
    from verification.checks import Finding
    from verification.report import summary, verdict

    ok = CaseResult("ok", checks=[relative_check("V2", "f", "Hz", 1.0, "a", 1.0, "b", 1e-3)])
    assert verdict(summary([ok])) == ("pass", "ALL PASSED")
    ok.findings.append("UNSTABLE: 1 eigenvalue with positive real part")           # plain str: critical
    ok.findings.append(Finding("negative phase margin -3 deg at 2.1 Hz", "critical", "V8"))
    ok.findings.append(Finding("barely damped", "warning"))
    s = summary([ok])
    assert s["critical_findings"] == 2 and s["all_passed"] is True
    assert verdict(s) == ("critical", "ALL CHECKS PASSED, 2 CRITICAL FINDINGS")
    txt = format_table([ok])
    assert "CRITICAL: UNSTABLE" in txt and "CRITICAL [V8]: negative phase margin" in txt
    assert "WARNING: barely damped" in txt
    assert "ALL PASSED" not in txt.splitlines()[-1]
    doc = json.loads(json.dumps(results_to_json([ok], command="c", settings={})))
    validate_results_json(doc)
    assert [f["severity"] for f in doc["cases"][0]["findings"]] == ["critical", "critical", "warning"]
    bad = copy.deepcopy(doc)
    bad["summary"]["critical_findings"] = 0
    with pytest.raises(ValueError, match=r"summary\.critical_findings"):
        validate_results_json(bad)
    bad = copy.deepcopy(doc)
    bad["cases"][0]["findings"][0]["severity"] = "fatal"
    with pytest.raises(ValueError, match=r"cases\[0\]\.findings\[0\]\.severity: expected one of info/warning/critical"):
        validate_results_json(bad)


def test_shipped_schema_is_draft_2020_12_and_matches_schema_md():
    import jsonschema

    from verification.report import load_schema

    schema = load_schema()
    jsonschema.Draft202012Validator.check_schema(schema)
    assert schema["$schema"] == "https://json-schema.org/draft/2020-12/schema"
    md = (Path(__file__).resolve().parents[1] / "verification" / "SCHEMA.md").read_text()
    assert "version 2" in md
    # every field of the schema is described in SCHEMA.md, and every required field is listed there
    defs = schema["$defs"]
    for obj in (schema, schema["properties"]["summary"], defs["case"], defs["check"], defs["finding"],
                defs["run_provenance"]):
        for name in obj["properties"]:
            assert f"`{name}`" in md, name
