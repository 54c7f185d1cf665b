"""`masv diff A B`: regression review of two results.json files (real rs25-simplex runs, one edited)."""
from __future__ import annotations

import copy
import dataclasses
import json
from pathlib import Path

import pytest

from verification.checks import CaseResult, relative_check
from verification.cli import main
from verification.report import document_text, results_to_json
from verification.results_diff import diff_documents, diff_files

PROV = {"project": "masv-xverify", "project_version": "0", "source_revision": "unknown", "source_dirty": None,
        "python": "3", "platform": "test", "packages": {}}


@pytest.fixture(scope="module")
def real():
    from verification.cases import load_case
    from verification.runner import run_case

    r = run_case(load_case("rs25-simplex"))
    assert r.status == "pass" and len(r.checks) >= 8
    return r


def _write(path: Path, results) -> Path:
    path.write_text(document_text(results_to_json(results, command="masv verify", settings={}, provenance=PROV)))
    return path


def _copy(r: CaseResult) -> CaseResult:
    return dataclasses.replace(r, checks=list(r.checks), findings=list(r.findings), figures={}, figure_checks={})


def _index(r: CaseResult, quantity: str) -> int:
    return next(i for i, c in enumerate(r.checks) if c.quantity == quantity and c.error_kind == "relative")


def test_identical_runs_show_no_change_and_exit_0(real, tmp_path, capsys):
    a = _write(tmp_path / "a.json", [real])
    b = _write(tmp_path / "b.json", [_copy(real)])
    assert main(["diff", str(a), str(b)]) == 0
    assert "no changes beyond the threshold" in capsys.readouterr().out
    assert main(["diff", str(a), str(b), "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["changed"] is False and d["flipped"] == [] and d["moved"] == []


def test_flipped_moved_removed_and_new_finding_are_reported(real, tmp_path, capsys):
    b_res = _copy(real)
    # a moved value: the MASV pendulum frequency shifted by half its tolerance (still passing)
    i = _index(b_res, "pendulum frequency f_p")
    c = b_res.checks[i]
    shifted = c.reference * (1 + 0.5 * c.tolerance)
    b_res.checks[i] = relative_check(c.id, c.quantity, c.unit, c.reference, c.reference_source, shifted,
                                     c.value_source, c.tolerance, c.note, c.signals)
    assert b_res.checks[i].passed
    # a flipped check: the load resonance 3 tolerances off
    j = _index(b_res, "load resonance f_L")
    c = b_res.checks[j]
    b_res.checks[j] = relative_check(c.id, c.quantity, c.unit, c.reference, c.reference_source,
                                     c.reference * (1 + 3 * c.tolerance), c.value_source, c.tolerance, c.note, c.signals)
    removed = b_res.checks.pop()                     # a check that disappeared
    b_res.add_finding("UNSTABLE: MASV has 1 eigenvalue(s) with positive real part", "critical", "V2")
    a = _write(tmp_path / "a.json", [real])
    b = _write(tmp_path / "b.json", [b_res])

    assert main(["diff", str(a), str(b)]) == 1
    text = capsys.readouterr().out
    assert "FLIPPED PASS -> FAIL: rs25-simplex: V2 load resonance f_L" in text
    assert "moved: rs25-simplex: V2 pendulum frequency f_p" in text
    assert f"check removed: rs25-simplex: {removed.id} {removed.quantity}" in text
    assert "finding added (rs25-simplex, critical): UNSTABLE" in text
    assert "case rs25-simplex: status pass -> fail" in text

    d = diff_files(a, b)
    assert [f["quantity"] for f in d["flipped"]] == ["load resonance f_L"]
    moved = {m["quantity"]: m for m in d["moved"]}
    # the 3-tolerance move of the flipped check is a move too; the f_p move is 0.5 tolerance > 0.1
    assert set(moved) == {"pendulum frequency f_p", "load resonance f_L"}
    ch = {m["field"]: m for m in moved["pendulum frequency f_p"]["changes"]}
    assert set(ch) == {"error", "compared.value"}
    assert ch["error"]["threshold"] == pytest.approx(0.1 * real.checks[i].tolerance)
    # above the threshold only what moved by more than 0.6 tolerance stays
    d = diff_files(a, b, rel_tol=0.6)
    assert {m["quantity"] for m in d["moved"]} == {"load resonance f_L"}


def test_checks_are_matched_by_signals_not_by_position(tmp_path):
    def case(order):
        checks = {"p": relative_check("V8", "Bode peak", "Hz", 9.5, "MASV", 9.5, "Exudyn", 1e-3,
                                      signals=("x_a[E1-pitch]", "i_c[E1-pitch]")),
                  "y": relative_check("V8", "Bode peak", "Hz", 12.0, "MASV", 12.0, "Exudyn", 1e-3,
                                      signals=("x_a[E1-yaw]", "i_c[E1-yaw]"))}
        return CaseResult("c", checks=[checks[k] for k in order])

    a = results_to_json([case("py")], command="", settings={}, provenance=PROV)
    b = results_to_json([case("yp")], command="", settings={}, provenance=PROV)
    assert diff_documents(a, b)["changed"] is False
    # the same two checks with their signal names swapped are two changes
    b2 = copy.deepcopy(a)
    b2["cases"][0]["checks"][0]["signals"], b2["cases"][0]["checks"][1]["signals"] = \
        a["cases"][0]["checks"][1]["signals"], a["cases"][0]["checks"][0]["signals"]
    d = diff_documents(a, b2)
    assert len(d["moved"]) == 2 and all(m["changes"][0]["field"] == "reference.value" for m in d["moved"])


def test_cases_added_and_removed(real, tmp_path):
    other = CaseResult("extra", checks=[relative_check("V2", "f", "Hz", 1.0, "a", 1.0, "b", 1e-3)])
    d = diff_documents(results_to_json([real], command="", settings={}, provenance=PROV),
                       results_to_json([other], command="", settings={}, provenance=PROV))
    assert d["cases_added"] == ["extra"] and d["cases_removed"] == ["rs25-simplex"] and d["changed"]
    assert d["checks_added"] == [] and d["checks_removed"] == []   # checks of unmatched cases are not repeated


def test_version_1_documents_are_read(real, tmp_path):
    doc = results_to_json([real], command="", settings={}, provenance=PROV)
    v1 = copy.deepcopy(doc)
    v1["version"] = 1
    for c in v1["cases"]:
        c["findings"] = [f["text"] for f in c["findings"]]
        for k in c["checks"]:
            del k["signals"]
        del c["provenance"], c["figure_checks"]
    del v1["provenance"]
    (tmp_path / "v1.json").write_text(json.dumps(v1))
    (tmp_path / "v2.json").write_text(json.dumps(doc))
    assert diff_files(tmp_path / "v1.json", tmp_path / "v2.json")["changed"] is False


@pytest.mark.parametrize("content, message", [
    (None, "cannot read"),
    ("{not json", "not a JSON file"),
    (b"\xff\xfe\x00binary", "not a JSON file"),
    ('{"schema": "something-else"}', "not a masv results.json"),
    ('[1, 2]', "not a masv results.json"),
    ('{"schema": "masv-verify", "version": 3}', "schema version 3"),
    ('{"schema": "masv-verify", "version": 2, "cases": []}', "not a valid masv-verify document: created: missing"),
    ("DIR", "is a directory"),
])
def test_bad_input_exits_2_with_a_message(real, tmp_path, capsys, content, message):
    good = _write(tmp_path / "good.json", [real])
    bad = tmp_path / "bad.json"
    if content == "DIR":
        bad.mkdir()
    elif isinstance(content, bytes):
        bad.write_bytes(content)
    elif content is not None:
        bad.write_text(content)
    assert main(["diff", str(good), str(bad)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("masv: error: B: ") and message in err, err
    assert main(["diff", str(bad), str(good)]) == 2
    assert capsys.readouterr().err.startswith("masv: error: A: ")


@pytest.mark.parametrize("value", ["-0.1", "nan", "inf"])
def test_bad_rel_tol_exits_2(real, tmp_path, capsys, value):
    good = _write(tmp_path / "good.json", [real])
    assert main(["diff", str(good), str(good), "--rel-tol", value]) == 2
    assert "--rel-tol" in capsys.readouterr().err
