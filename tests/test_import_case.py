"""A verification engineer's own Nastran / Abaqus model verified end to end.

The Nastran variant also gives modes beside the matrices (the modal route, V13).

The embedded FE model is exported (``masv export``), imported again (on the fly through an
interface TOML named by the case, or through ``masv import`` to a ``.npz``), and ``run_case`` on
the case naming it gives the same checks passing as the native run, with the native run's modes
to 1e-9 relative.  V4 runs on the imported model itself (the native run coarsens its generated
mesh), so it is matched by id only; V11 is checked against the native run's values stored as the
baseline of the imported model's content (an imported model has no shipped baseline).
"""
import numpy as np
import pytest

from fem_models.configs import config_path
from masv.validation import ValidationError
from verification.baseline import store_baseline
from verification.cases import load_case, load_case_file
from verification.cli import main
from verification.runner import run_case
from verification.suite.fem import V4_MAX_DENSE_DOFS

from .import_helpers import add_modes, imported_case_file
from .toml_text import dumps, embedded_case_doc


def _key(c):
    # V11's reference names its baseline's date: the shipped one natively, the native values here
    return (c.id, c.quantity, c.value_source, c.reference_source if c.id != "V11" else "baseline")


def _elastic_modes_agree(native, imported, rel=1e-9):
    fa = np.asarray(native.settings["fem_modes_hz"])
    fb = np.asarray(imported.settings["fem_modes_hz"])
    assert fa.shape == fb.shape
    el = fa > 1e-3
    assert np.all(fb[~el] < 1e-3)                                # the gimbal modes are exactly 0
    # each frequency to ``rel`` of itself (the gimbal residual vectors, SPEC 4.6, reach 7 kHz)
    assert np.abs(fb[el] / fa[el] - 1).max() < rel


def _same_checks(native, imported):
    """Every check of the native run is in the imported run with the same verdict (V4 by id)."""
    assert native.error is None and imported.error is None, (native.error, imported.error)
    a = {_key(c): c for c in native.checks if c.id != "V4"}
    b = {_key(c): c for c in imported.checks if c.id not in ("V4", "V13")}   # V13: the modal route only
    assert sorted(a) == sorted(b)
    for k, c in a.items():
        assert b[k].passed == c.passed, k
        # the same matrices: the same errors, far inside every tolerance (ARPACK seeded identically)
        if c.tolerance and np.isfinite(c.error):
            assert abs(b[k].error - c.error) <= 1e-3 * c.tolerance, (k, b[k].error, c.error)
    v4a = [c.passed for c in native.checks if c.id == "V4"]
    v4b = [c.passed for c in imported.checks if c.id == "V4"]
    assert v4a and all(v4a)
    if imported.settings["system_dofs"] <= V4_MAX_DENSE_DOFS:        # V4 on the imported model itself
        assert v4b and all(v4b)
    else:                                                            # too large: said, not dropped
        assert not v4b and any(f.check_id == "V4" and "not applicable" in f.text for f in imported.findings)
    assert any("V11" == c.id for c in imported.checks)
    return len(b)


def _native_and_baseline(name, quick, case_imp, tmp_path):
    native = run_case(load_case(name), quick=quick)
    store_baseline(case_imp, quick, native.settings["baseline_values"], tmp_path / "baselines")
    return native


@pytest.fixture(scope="module")
def single_engine_native():
    return run_case(load_case("single-engine"), quick=True)


@pytest.mark.slow
@pytest.mark.parametrize("fmt, units, route", [("nastran", "in-lbf-s", "interface"), ("abaqus", "SI", "npz")])
def test_single_engine_imported_verifies_like_native(single_engine_native, fmt, units, route, tmp_path):
    native = single_engine_native
    maxh = load_case("single-engine").settings(True).maxh
    assert main(["export", fmt, "--case", "single-engine", "--maxh", str(maxh), "--units", units,
                 "-o", str(tmp_path / "model")]) == 0
    structure = tmp_path / "model" / "interface.toml"
    if route == "interface":               # and the modal route: modes beside the matrices (V13)
        from fem_models.io.assemble import import_model
        from fem_models.system import assemble_system
        hw = load_case("single-engine").hardware
        system = assemble_system(import_model(structure, hardware=hw), hw)
        structure = add_modes(tmp_path / "model", system, 2 + load_case("single-engine").settings(True).fem_modes,
                              units=units)
    if route == "npz":
        assert main(["import", fmt, "--interface", str(structure), "-o", str(tmp_path / "model.npz")]) == 0
        structure = tmp_path / "model.npz"
    case = imported_case_file("single-engine", structure, tmp_path / "case.toml", quick=True)
    assert case.hardware.structure.imported
    store_baseline(case, True, native.settings["baseline_values"], tmp_path / "baselines")
    imported = run_case(case, quick=True, baselines=(tmp_path / "baselines",))
    _elastic_modes_agree(native, imported)
    assert _same_checks(native, imported) >= 30
    assert imported.passed == native.passed
    assert imported.provenance.get("mesh_sha256")
    v13 = [c for c in imported.checks if c.id == "V13"]
    if route == "interface":
        assert len(v13) == 5 and all(c.passed for c in v13)
    else:
        assert not v13 and any(f.check_id == "V13" and "not applicable" in f.text for f in imported.findings)


@pytest.mark.slow
def test_imported_case_cli_runs_verify_config(tmp_path):
    """``masv verify --config`` on a case naming an interface TOML: exit 0/1 like any case, a
    report, and V4 on the model itself."""
    assert main(["export", "nastran", "--case", "single-engine", "--maxh", "0.3", "-o", str(tmp_path / "m")]) == 0
    imported_case_file("single-engine", "m/interface.toml", tmp_path / "case.toml", quick=True)
    rc = main(["verify", "--config", str(tmp_path / "case.toml"), "--quick", "--out", str(tmp_path / "out"),
               "--json", str(tmp_path / "r.json")])
    assert rc in (0, 1)
    import json
    doc = json.loads((tmp_path / "r.json").read_text())
    checks = doc["cases"][0]["checks"]
    assert any(c["id"] == "V4" and "imported model itself" in c["note"] for c in checks)
    assert {c["id"] for c in checks} >= {"V3", "V4", "V5", "V6", "V7", "V8", "V9", "V10"}


def test_v4_not_applicable_on_a_large_imported_model(monkeypatch):
    """Above the dense limit V4 is reported as not applicable, with the reason (never dropped)."""
    from fem_models.structures import build_structure
    from fem_models.system import assemble_system
    from verification.checks import CaseResult
    from verification.suite import fem

    hw = load_case("single-engine").hardware
    import dataclasses
    system = assemble_system(build_structure(hw, maxh=0.3), hw)
    hw_imp = dataclasses.replace(hw, structure=dataclasses.replace(hw.structure, generator="", maxh=None, params={},
                                                                   file=str(config_path("single-engine").with_suffix(".npz"))))
    monkeypatch.setattr(fem, "V4_MAX_DENSE_DOFS", system.M.shape[0] - 1)
    res = CaseResult("x")
    fem.v4(hw_imp, res, system)
    assert not [c for c in res.checks if c.id == "V4"]
    assert any(f.check_id == "V4" and "not applicable" in f.text for f in res.findings)


def test_imported_structure_field_is_strict(tmp_path):
    doc = embedded_case_doc("single-engine")
    doc["quick"].pop("maxh")
    p = tmp_path / "case.toml"
    for structure, field, msg in (
            ({"file": "nowhere.npz"}, "hardware.structure.file", "no such file"),
            ({"file": 3}, "hardware.structure.file", "string"),
            ({"file": "case.toml", "maxh": 0.1}, "hardware.structure", "unknown keys"),
            ({"file": "case.toml", "generator": "single_engine"}, "hardware.structure", "unknown keys")):
        doc["hardware"]["structure"] = structure
        p.write_text(dumps(doc), encoding="utf-8")
        with pytest.raises(ValidationError, match=msg) as e:
            load_case_file(p)
        assert field in str(e.value)
    (tmp_path / "m.bdf").write_text("")
    doc["hardware"]["structure"] = {"file": "m.bdf"}
    p.write_text(dumps(doc), encoding="utf-8")
    with pytest.raises(ValidationError, match="'.npz'.*'.toml'"):
        load_case_file(p)
    # a mesh size for a structure that has none
    assert main(["export", "abaqus", "--case", "single-engine", "--maxh", "0.3", "-o", str(tmp_path / "m")]) == 0
    doc["hardware"]["structure"] = {"file": "m/interface.toml"}
    doc["quick"]["maxh"] = 0.2
    p.write_text(dumps(doc), encoding="utf-8")
    with pytest.raises(ValidationError, match=r"\[quick\].maxh.*imported model"):
        load_case_file(p)


def test_bad_interface_exits_2_before_any_work(tmp_path, capsys):
    assert main(["export", "nastran", "--case", "single-engine", "--maxh", "0.3", "-o", str(tmp_path / "m")]) == 0
    text = (tmp_path / "m" / "interface.toml").read_text()
    (tmp_path / "m" / "interface.toml").write_text(text.replace('matrices = "model.op4"', 'matrices = "gone.op4"'))
    imported_case_file("single-engine", "m/interface.toml", tmp_path / "case.toml", quick=True)
    assert main(["verify", "--config", str(tmp_path / "case.toml"), "--quick", "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert "interface.toml:model.matrices" in err and "gone.op4" in err
    assert not (tmp_path / "out").exists()
    # a .npz that is not a masv-femesh file: exit 2 from the preflight, naming the file
    (tmp_path / "bad.npz").write_bytes(b"not a zip")
    imported_case_file("single-engine", "bad.npz", tmp_path / "case2.toml", quick=True)
    assert main(["verify", "--config", str(tmp_path / "case2.toml"), "--quick", "--out", str(tmp_path / "out")]) == 2
    assert "bad.npz" in capsys.readouterr().err


@pytest.mark.slow
@pytest.mark.parametrize("fmt, units", [("nastran", "in-lbf-s")])
def test_core_stage_imported_verifies_like_native(fmt, units, tmp_path):
    """The core stage (default settings) exported, imported in in-lbf-s and verified: the same
    checks pass as natively, modes to 1e-9.  About 3 x 80 s idle: run with ``-m slow``."""
    name = "core-stage-ambient"
    maxh = load_case(name).hardware.structure.maxh
    assert main(["export", fmt, "--case", name, "--maxh", str(maxh), "--units", units,
                 "-o", str(tmp_path / "model")]) == 0
    case = imported_case_file(name, tmp_path / "model" / "interface.toml", tmp_path / "case.toml", quick=False)
    native = _native_and_baseline(name, False, case, tmp_path)
    imported = run_case(case, quick=False, baselines=(tmp_path / "baselines",))
    _elastic_modes_agree(native, imported)
    _same_checks(native, imported)
    assert imported.passed == native.passed
