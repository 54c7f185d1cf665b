"""V11 baselines keyed by the input as written: the key follows what the user wrote (the case
and hardware tables, the settings that determine the baseline values), not the case name and not
values the code derives from it (a preset's parameters, a default)."""
from __future__ import annotations

import json

import pytest

from verification import cli
from verification.baseline import BASELINE_DIR, baseline_key, find_baseline, key_document, v11
from verification.cases import case_from_dict, case_names, load_case

from tests.toml_text import dumps, embedded_case_doc, mutate

DOCS = {n: embedded_case_doc(n) for n in case_names()}
A0, A1, E0 = ("hardware", "actuators", 0), ("hardware", "actuators", 1), ("hardware", "engines", 0)


def _case(name, *muts):
    doc = DOCS[name]
    for p, v in muts:
        doc = mutate(doc, p, v)
    return case_from_dict(doc)


@pytest.mark.slow
def test_each_embedded_file_is_found_by_its_case_and_only_by_it():
    keys = {(n, q): baseline_key(load_case(n), q) for n in case_names() for q in (False, True)}
    # default and quick differ (mesh and modes), simplex quick = default (no setting enters)
    assert keys[("rs25-simplex", False)] == keys[("rs25-simplex", True)]
    fem = [k for (n, q), k in keys.items() if n != "rs25-simplex"]
    n_fem = len([n for n in case_names() if n != "rs25-simplex"])
    assert len(set(fem)) == len(fem) == 2 * n_fem
    files = sorted(BASELINE_DIR.glob("*.json"))
    assert len(files) == 2 * n_fem + 1                   # one per FEM case and setting, one for the simplex
    for (n, q), k in keys.items():
        data, p = find_baseline(load_case(n), q)
        assert data["key"] == k and data["case"] == n


def test_an_edited_copy_that_keeps_its_name_gets_no_baseline():
    case = _case("single-engine", (A0 + ("overrides",), {"K_ac": 1.0e8}))
    assert case.name == "single-engine"
    assert find_baseline(case, False) is None and find_baseline(case, True) is None
    checks, missing = v11(case, False, {"pendulum_hz": [7.8, 7.8]})
    assert checks == [] and "no baseline for case 'single-engine'" in missing


def test_an_unchanged_copy_under_another_name_finds_the_embedded_baseline():
    case = _case("single-engine", (("name",), "my-copy"), (("description",), "mine"), (("hardware", "name"), "x"),
                 (("hardware", "description"), "y"))
    for quick in (False, True):
        data, p = find_baseline(case, quick)
        assert data["case"] == "single-engine" and p.parent == BASELINE_DIR
    stored = find_baseline(load_case("single-engine"), False)[0]["values"]
    checks, missing = v11(case, False, stored)
    assert missing is None and checks and all(c.passed for c in checks)


def test_swapping_two_actuators_names_changes_the_key():
    hw = DOCS["single-engine"]["hardware"]["actuators"]
    swapped = _case("single-engine", (A0 + ("name",), hw[1]["name"]), (A1 + ("name",), hw[0]["name"]))
    assert baseline_key(swapped, False) != baseline_key(load_case("single-engine"), False)
    assert find_baseline(swapped, False) is None


@pytest.mark.parametrize("path,value", [
    (("analysis", "fem_modes"), 30), (("analysis", "cutoff_hz"), 80.0), (("analysis", "residual"), False),
    (("analysis", "damping"), {"zeta": 0.01}), (("analysis", "damping"), {"f_ref_hz": 9.5}), (("analysis", "maxh"), 0.12), (E0 + ("thrust",), 1.0e6),
    (("hardware", "gravity"), [0.0, 0.0, -9.81]), (("hardware", "structure", "params", "arm_depth"), 0.14),
    (("hardware", "structure", "material", "E"), 2.1e11), (E0 + ("nozzle", "sections"), 256),
    (A0 + ("engine_point",), [0.75, 0.0, -0.56]),
    (("analysis", "condensation"), "paper"), (("analysis", "damped_static_modes"), False),   # both move V11
    # a value written out equal to a default or a preset's is another input: it keeps its value
    # when the default or the preset changes, the one left to the preset moves
    (("analysis", "maxh"), 0.1),                      # the structure's own maxh, written as an override
    (("analysis", "condensation"), "loaded"),         # the default's effective condensation, written out
    (A0 + ("overrides",), {"K_ac": 1.2e8}),           # the preset's own value, written out
])
def test_what_determines_the_values_changes_the_key(path, value):
    assert baseline_key(_case("single-engine", (path, value)), False) != baseline_key(load_case("single-engine"), False)


@pytest.mark.parametrize("path,value", [
    (("analysis", "cb_modes"), 30), (("analysis", "static_modes"), "RBE3"), (("analysis", "step_h"), 1e-4),
    (("analysis", "band_hz"), [1.0, 20.0]), (("analysis", "n_freq"), 100), (("analysis", "cutoffs_hz"), [60.0, 100.0]),
    (("analysis", "eig_max_hz"), 30.0), (("analysis", "step_actuator"), "E1-yaw"),
    (E0 + ("thrust",), 0),                            # 0 as a TOML integer
    (E0 + ("gimbal",), [-0.0, 0.0, 0.0]),             # -0.0
])
def test_what_does_not_determine_the_values_keeps_the_key(path, value):
    assert baseline_key(_case("single-engine", (path, value)), False) == baseline_key(load_case("single-engine"), False)


def test_the_key_document_is_the_input_as_written():
    """single-engine --quick: the [analysis] keys V11 depends on with [quick]'s overrides, as
    written (no defaults filled in), and the shipped hardware file's tables with the actuators'
    preset by name, not its parameters."""
    doc = key_document(load_case("single-engine"), True)
    assert doc["settings"] == "quick"
    assert doc["analysis"] == {"fem_modes": 24.0, "cutoff_hz": 250.0, "maxh": 0.2}
    assert "name" not in doc["hardware"] and "description" not in doc["hardware"]
    assert [a["preset"] for a in doc["hardware"]["actuators"]] == ["rs25", "rs25"]
    assert not any("K_ac" in json.dumps(a) for a in doc["hardware"]["actuators"])
    assert doc["hardware"]["engines"][0]["nozzle"] == {}


def _stiffer_preset(monkeypatch, factor):
    """The shared RS-25 actuator preset with K_ac times ``factor`` (a code change of the preset)."""
    import dataclasses

    from masv import params

    base = params.PRESETS["rs25"]
    monkeypatch.setitem(params.PRESETS, "rs25", lambda: dataclasses.replace(base(), K_ac=base().K_ac * factor))


def test_a_changed_preset_keeps_the_key_so_the_shipped_baseline_is_found(monkeypatch):
    before = {n: baseline_key(load_case(n), True) for n in ("single-engine", "rs25-simplex")}
    _stiffer_preset(monkeypatch, 0.8)
    assert load_case("single-engine").hardware.actuators[0].params.K_ac == pytest.approx(0.96e8)
    for n, k in before.items():
        assert baseline_key(load_case(n), True) == k
        assert find_baseline(load_case(n), True) is not None


def test_a_changed_preset_fails_v11_on_the_simplex_case(monkeypatch):
    """rs25-simplex: K_ac x 0.8 moves the pendulum mode (Eq. 9, K_T the series spring of K_ac and
    K_L: f_p from 7.82 to 7.34 Hz by hand) and not the load resonance (Eq. 10): V11's pendulum
    check fails, the load-resonance check passes."""
    from verification.suite.simplex import simplex_frequencies

    _stiffer_preset(monkeypatch, 0.8)
    case = load_case("rs25-simplex")
    checks, missing = v11(case, False, simplex_frequencies(*case.simplex))
    assert missing is None
    by = {c.quantity: c for c in checks}
    f_p = by["pendulum mode 1 frequency"]
    K_T = 1 / (1 / 5.7e7 + 1 / 0.96e8)
    assert f_p.value == pytest.approx((K_T * 0.75**2 / 9.0e3) ** 0.5 / (2 * 3.141592653589793), rel=1e-9)
    assert not f_p.passed and by["load-resonance mode 1 frequency"].passed


@pytest.mark.slow
def test_a_changed_preset_fails_v11_on_single_engine(monkeypatch, capsys):
    """The shared RS-25 preset with K_ac x 0.8 on the embedded single-engine case: `masv baseline
    check` FAILS (exit 1) on the pendulum modes, where the derived key used to find no baseline
    and switch V11 off."""
    _stiffer_preset(monkeypatch, 0.8)
    assert cli.main(["baseline", "check", "--case", "single-engine", "--quick"]) == 1
    out = capsys.readouterr().out
    assert "single-engine: FAIL" in out and "pendulum mode" in out and "load-resonance" not in out


def test_an_embedded_case_without_its_baseline_fails_v11(monkeypatch, tmp_path):
    from verification import baseline

    monkeypatch.setattr(baseline, "BASELINE_DIR", tmp_path)          # the shipped files are gone
    checks, missing = v11(load_case("rs25-simplex"), False, {"pendulum_hz": [7.8]})
    assert missing is None and len(checks) == 1 and not checks[0].passed
    assert checks[0].id == "V11" and "masv baseline update" in checks[0].note


def test_update_records_the_reason_and_what_it_replaces(tmp_path, capsys):
    store = tmp_path / "b"
    assert cli.main(["baseline", "update", "--case", "rs25-simplex", "--into", str(store)]) == 2
    assert "--reason" in capsys.readouterr().err and not store.exists()
    assert cli.main(["baseline", "update", "--case", "rs25-simplex", "--into", str(store), "--reason", "first"]) == 0
    assert cli.main(["baseline", "update", "--case", "rs25-simplex", "--into", str(store), "--reason", "again"]) == 0
    files = list(store.glob("*.json"))
    assert len(files) == 1
    data = json.loads(files[0].read_text())
    assert data["reason"] == "again" and data["previous"]["reason"] == "first"
    assert data["previous"]["values"] == data["values"]


def test_update_into_a_directory_and_verify_with_it(tmp_path, capsys):
    """An edited simplex case: no baseline at first (a finding), then stored outside the package
    with `masv baseline update --config F --into DIR`, found by `masv verify --baselines DIR`."""
    doc = mutate(DOCS["rs25-simplex"], ("simplex", "load", "K_L"), 6.0e7)
    shipped = sorted(BASELINE_DIR.glob("*.json"))
    cfg = tmp_path / "edited.toml"
    cfg.write_text(dumps(doc), encoding="utf-8")
    j1 = tmp_path / "r1.json"
    assert cli.main(["verify", "--config", str(cfg), "--out", str(tmp_path / "r1"), "--json", str(j1)]) == 0
    case = json.loads(j1.read_text())["cases"][0]
    assert not [c for c in case["checks"] if c["id"] == "V11"]
    assert any("no baseline" in (f["text"] if isinstance(f, dict) else f) for f in case["findings"])
    store = tmp_path / "baselines"
    assert cli.main(["baseline", "update", "--config", str(cfg), "--into", str(store), "--reason", "edited K_L"]) == 0
    assert cli.main(["baseline", "check", "--config", str(cfg), "--into", str(store)]) == 0
    assert len(list(store.glob("*.json"))) == 1 and sorted(BASELINE_DIR.glob("*.json")) == shipped   # package untouched
    j2 = tmp_path / "r2.json"
    assert cli.main(["verify", "--config", str(cfg), "--out", str(tmp_path / "r2"), "--json", str(j2),
                     "--baselines", str(store)]) == 0
    v11_checks = [c for c in json.loads(j2.read_text())["cases"][0]["checks"] if c["id"] == "V11"]
    assert len(v11_checks) == 2 and all(c["passed"] for c in v11_checks)
