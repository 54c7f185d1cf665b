"""The verification suite end to end: the command line, its JSON, exit codes, and that it catches
the errors it exists to catch (a deliberately perturbed model makes the right checks fail)."""
import json

import pytest

from masv.modal_data import ModalData
from verification import cli
from verification.cases import load_case
from verification.report import validate_results_json
from verification.runner import run_case


def run_cli(args):
    return cli.main(args)


def test_verify_simplex_json(tmp_path, capsys):
    out = tmp_path / "r.json"
    rep = tmp_path / "report"
    assert run_cli(["verify", "--case", "rs25-simplex", "--out", str(rep), "--json", str(out)]) == 0
    doc = json.loads(out.read_text())
    assert json.loads((rep / "results.json").read_text())["summary"] == doc["summary"]
    assert (rep / "report.html").stat().st_size > 1000
    validate_results_json(doc)
    ids = {c["id"] for c in doc["cases"][0]["checks"]}
    assert {"V1", "V2"} <= ids
    assert doc["summary"]["all_passed"] is True
    assert "PASS" in capsys.readouterr().out


@pytest.fixture(scope="module")
def single_quick():
    return run_case(load_case("single-engine"), quick=True)


@pytest.mark.slow
def test_single_engine_quick_case_passes_every_check(single_quick):
    r = single_quick
    assert r.error is None, r.error
    failed = [(c.id, c.quantity, c.error, c.tolerance) for c in r.checks if not c.passed]
    assert not failed
    ids = {c.id for c in r.checks}
    assert {"V3", "V4", "V5", "V6", "V7", "V8", "V9", "V10"} <= ids
    assert {"bode_x_a", "nichols", "step", "ks_convergence"} <= set(r.figures)


def _perturb(monkeypatch, how):
    import fem_models.modes as modes
    original = modes.compute_modal_data

    def perturbed(*a, **k):
        out = original(*a, **k)
        md, modes_ = out if isinstance(out, tuple) else (out, None)
        g = md.gamma.copy()
        if how == "gamma_sign":
            g[:, 0] *= -1.0
        elif how == "moment_arm":
            g[: md.n_rigid, 0] *= 1.1
        md = ModalData(md.omega, md.zeta, g, md.actuator_names, md.actuator_engine, md.engines,
                       md.R_res, md.S_res, md.gravity, md.rigid_tol_hz, md.provenance,
                       n_residual_vectors=md.n_residual_vectors)
        return md if modes_ is None else (md, modes_)
    monkeypatch.setattr(modes, "compute_modal_data", perturbed)


@pytest.mark.slow
def test_wrong_moment_arm_is_caught(monkeypatch):
    _perturb(monkeypatch, "moment_arm")
    r = run_case(load_case("single-engine"), quick=True)
    failed = {c.id for c in r.checks if not c.passed}
    assert "V5" in failed          # rigid-mode gamma against the Pinocchio stroke Jacobian
    assert "V6" in failed          # spring frequencies against the full FEM
    assert "V8" in failed          # closed loop against Exudyn


@pytest.mark.slow
def test_wrong_gamma_sign_is_caught_and_reported(monkeypatch, tmp_path):
    _perturb(monkeypatch, "gamma_sign")
    out = tmp_path / "r.json"
    assert run_cli(["verify", "--case", "single-engine", "--quick", "--out", str(tmp_path / "rep"),
                    "--json", str(out)]) == 1
    doc = json.loads(out.read_text())
    validate_results_json(doc)
    case = doc["cases"][0]
    # damped, the flipped sign no longer makes MASV unstable (it did at zeta = 0, with an
    # undamped mode on the edge); it is caught by the comparison with Exudyn, and the case fails
    assert any(not c["passed"] and c["id"] == "V8" for c in case["checks"])
    assert doc["summary"]["cases_failed"] == 1


@pytest.mark.parametrize("text,field", [
    ("name = 'x'\nkind = 'fem'\n[analysis\n", "malformed TOML"),
    ("name = 'x'\nkind = 'simplex'\n[analysis]\nbogus = 1\n", "analysis"),
    ("name = 'x'\nkind = 'fem'\n", "hardware"),
    ("name = 'x'\nkind = 'plate'\n", "kind"),
    ("name = 'x'\nkind = 'simplex'\n[simplex.load]\nJ_n = -1.0\n", "J_n"),
    ("name = 'x'\nkind = 'simplex'\n[analysis]\ncutoffs_hz = [100.0, 50.0]\n", "cutoffs_hz"),
])
def test_malformed_configs_exit_2_naming_the_field(tmp_path, capsys, text, field):
    p = tmp_path / "case.toml"
    p.write_text(text)
    assert run_cli(["verify", "--config", str(p)]) == 2
    err = capsys.readouterr().err
    assert field in err and str(p) in err


def test_inconsistent_hardware_is_named(tmp_path, capsys):
    # the embedded case names its hardware; an edited copy of that hardware is referenced by file
    from fem_models.configs import config_path
    case_text = open(load_case("single-engine").source).read()
    assert 'hardware = "single-engine"' in case_text
    p = tmp_path / "bad.toml"
    p.write_text(case_text.replace('hardware = "single-engine"', 'hardware = { file = "hw.toml" }'))
    src = config_path("single-engine")
    text = open(src).read().replace('engine = "E1"', 'engine = "E9"', 1)
    (tmp_path / "hw.toml").write_text(text)
    assert run_cli(["verify", "--config", str(p)]) == 2
    assert "E9" in capsys.readouterr().err
    text = open(src).read()
    bad = text.replace("engine_point = [0.7500, 0.0000, -0.5500]", "engine_point = [0.7500, 0.0000, 0.4500]")
    assert bad != text
    (tmp_path / "hw.toml").write_text(bad)
    assert run_cli(["verify", "--config", str(p)]) == 2
    assert "zero-length" in capsys.readouterr().err


def test_unknown_case_and_usage_errors_exit_2(capsys):
    assert run_cli(["verify", "--case", "nope"]) == 2
    assert "nope" in capsys.readouterr().err
    assert run_cli(["frobnicate"]) == 2


@pytest.mark.slow
def test_small_commands_json(capsys):
    assert run_cli(["cases", "--json"]) == 0
    names = {c["name"] for c in json.loads(capsys.readouterr().out)}
    assert {"rs25-simplex", "single-engine", "core-stage-ambient", "core-stage-hotfire"} <= names
    assert run_cli(["margins", "--case", "rs25-simplex", "--json"]) == 0
    m = json.loads(capsys.readouterr().out)["margins"]["A1"]
    assert m["gain_margin_db"] > 6
    assert run_cli(["modes", "--case", "rs25-simplex", "--json"]) == 0
    modes = json.loads(capsys.readouterr().out)
    assert modes["load_resonance_hz"][0] == pytest.approx(9.4994, rel=1e-4)
    assert run_cli(["geometry", "--case", "single-engine", "--json"]) == 0
    g = json.loads(capsys.readouterr().out)
    assert all(abs(abs(a["moment_arm_pitch_m"]) + abs(a["moment_arm_yaw_m"]) - 0.75) < 1e-9 for a in g["actuators"])
    assert run_cli(["frf", "--case", "rs25-simplex", "--json", "-n", "20"]) == 0
    f = json.loads(capsys.readouterr().out)
    assert len(f["frequency_hz"]) == 20
    # the simplex engine has no yaw actuator: its yaw angle is exactly decoupled (-inf dB, not an error)
    assert f["responses"]["beta_yaw[E1]"]["magnitude_db"][0] == "-inf"
    assert run_cli(["frf", "--case", "rs25-simplex", "-n", "30"]) == 0
    assert "x_a[A1]" in capsys.readouterr().out
    assert run_cli(["margins", "--case", "rs25-simplex", "--zeta", "-0.1"]) == 2
    assert "--zeta" in capsys.readouterr().err


def test_unstable_simplex_parameters_exit_1(tmp_path, capsys):
    """A servo loop gain far beyond the valve bandwidth destabilises the loop: reported, exit 1."""
    p = tmp_path / "u.toml"
    p.write_text("[actuator]\npreset = 'rs25'\nk_v = 60.0\n[load]\nJ_n = 9000.0\nR = 0.75\nK_L = 5.7e7\n")
    assert run_cli(["simplex", "--config", str(p)]) == 1
    assert "UNSTABLE" in capsys.readouterr().out


def test_a_case_that_errors_is_reported_and_the_next_still_runs(monkeypatch, tmp_path):
    import verification.suite.simplex as runner     # where the simplex formulations are built
    original, calls = runner.simplex_model, []

    def first_call_fails(*a, **k):
        calls.append(1)
        if len(calls) == 1:
            raise RuntimeError("injected failure")
        return original(*a, **k)

    monkeypatch.setattr(runner, "simplex_model", first_call_fails)
    out = tmp_path / "r.json"
    assert run_cli(["verify", "--case", "rs25-simplex", "--case", "rs25-simplex",
                    "--out", str(tmp_path / "rep"), "--json", str(out)]) == 1
    doc = json.loads(out.read_text())
    validate_results_json(doc)
    assert [c["status"] for c in doc["cases"]] == ["error", "pass"]
    assert "injected failure" in doc["cases"][0]["error"]
