"""The correlation fit recovers known parameters, whatever form and unit the data come in, and
says when it cannot be trusted.

Data: the model's own ``x_a / i_c`` with known parameters (simplex: K_L = 4.2e7 N/m against the
case's 5.70e7; FEM: the structure's stiffness times 1.3) and seeded 2 % relative complex noise of
known standard deviation (0.02 on the real and on the imaginary part).  The same data written as
linear magnitude, dB, in/mA (1 in/mA = 25.4 m/A) and UFF give the same fit.
"""
from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest
from scipy import stats

from verification import correlate as C
from verification import correlate_quality as Q
from verification import measured as M
from verification.cli import main

from .test_correlate_input import FREQ, K_L_TRUE, SIMPLEX, csv_text, simplex_H

ACT, LOAD = SIMPLEX.simplex
TARGET = C.simplex_target(ACT, LOAD)


def _se(r, name):
    """Standard error of the log estimate, from the (log-symmetric) 95 % interval."""
    lo, hi = r.ci95[name]
    return np.log(hi / lo) / (2 * stats.t.ppf(0.975, 2 * r.n - len(r.names)))


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_simplex_K_L_is_recovered_within_its_interval_at_the_noise_level(seed):
    r = C.fit_target(TARGET, M.Measured(FREQ, simplex_H(seed=seed)), ["K_L"])
    assert abs(np.log(r.values["K_L"] / K_L_TRUE)) < 3 * _se(r, "K_L"), r.values
    assert r.rms_residual == pytest.approx(0.02, rel=0.2)       # the noise put in
    assert r.noise_rms == pytest.approx(0.02, rel=0.2)          # and the estimate of it from the residual
    v = Q.assess(r, TARGET)
    assert v.verdict_text == "FIT WITHIN THE NOISE" and v.passed, v.summary_line


def test_simplex_K_L_scale_is_the_same_fit_as_K_L():
    meas = M.Measured(FREQ, simplex_H())
    a = C.fit_target(TARGET, meas, ["K_L"])
    b = C.fit_target(TARGET, meas, ["K_L_scale"])
    assert b.values["K_L_scale"] * LOAD.K_L == pytest.approx(a.values["K_L"], rel=1e-5)


def test_simplex_K_L_and_J_n_recovered_together():
    truth = {"K_L": K_L_TRUE, "J_n": 1.2 * LOAD.J_n}
    freq = np.geomspace(1.0, 40.0, 300)
    r = C.fit_target(TARGET, M.Measured(freq, simplex_H(freq, **truth)), ["K_L", "J_n"])
    for name, v in truth.items():
        assert abs(np.log(r.values[name] / v)) < 3 * _se(r, name), (name, r.values)
    assert r.units == {"K_L": "N/m", "J_n": "kg m^2"}


def _forms(tmp_path, freq, H):
    """The same measurement as linear m/A, dB re 1 m/A, linear in/mA, dB re 1 in/mA, real/imag in/mA."""
    files = {
        "linear": csv_text(freq, H),
        "dB": csv_text(freq, H, "magnitude_db"),
        "in/mA": csv_text(freq, H, header="freq_hz,magnitude [in/mA],phase_deg", scale=25.4),
        "dB in/mA": csv_text(freq, H, "magnitude_db", "freq_hz,magnitude [dB re 1 in/mA],phase_deg", scale=25.4),
        "real/imag in/mA": "# units: in/mA\n" + csv_text(freq, H, "real/imag", scale=25.4),
    }
    out = {}
    for k, text in files.items():
        p = tmp_path / (k.replace("/", "_").replace(" ", "_") + ".csv")
        p.write_text(text)
        out[k] = M.read_measured(p)
    return out


def test_simplex_fit_is_the_same_in_every_form_and_unit(tmp_path):
    fits = {k: C.fit_target(TARGET, m, ["K_L", "J_n"]) for k, m in _forms(tmp_path, FREQ, simplex_H()).items()}
    ref = fits["linear"]
    for k, r in fits.items():
        for n in ref.names:
            assert r.values[n] == pytest.approx(ref.values[n], rel=1e-8), (k, n)


def test_uff_in_in_per_mA_gives_the_fit_of_m_per_A(tmp_path):
    """ASCII UFF keeps 6 digits: the two files' fits agree to a small part of the interval."""
    meas = M.Measured(FREQ, simplex_H())
    fits = []
    for unit, factor in ((("m", "A"), 1.0), (("in", "mA"), 25.4)):
        p = tmp_path / f"{unit[0]}.uff"
        M.write_uff(p, meas, unit=unit, factor=factor)
        fits.append(C.fit_target(TARGET, M.read_measured(p), ["K_L"]))
    assert abs(np.log(fits[0].values["K_L"] / fits[1].values["K_L"])) < 0.05 * _se(fits[0], "K_L")


def test_first_order_lag_closed_form_and_an_undetermined_parameter():
    """H = a / (1 + i f / f_c): a and f_c recovered exactly from noise-free data (the residual is
    zero, so the intervals have zero width and are warned); a parameter the response does not
    depend on is undetermined, and the verdict says so."""
    params = {p.name: p for p in (C.Parameter("a", "m/A", 1.0, 0.01, 100.0, "gain"),
                                  C.Parameter("f_c", "Hz", 5.0, 0.1, 100.0, "corner"),
                                  C.Parameter("unused", "1", 1.0, 0.1, 10.0, "nothing"))}
    t = C.Target("lag", "A1", params, lambda f, v: v.get("a", 1.0) / (1 + 1j * f / v.get("f_c", 5.0)))
    f = np.geomspace(0.1, 100, 40)
    meas = M.Measured(f, 2.5 / (1 + 1j * f / 12.0))
    r = C.fit_target(t, meas, ["a", "f_c"])
    assert r.values == pytest.approx({"a": 2.5, "f_c": 12.0}, rel=1e-8)
    v = Q.assess(r, t)
    assert v.verdict_text.startswith("EXACT FIT") and v.passed
    assert sum("zero width" in x.text for x in v.findings) == 2
    r = C.fit_target(t, meas, ["a", "f_c", "unused"])
    assert r.undetermined == ("unused",) and np.isnan(r.ci95["unused"][0])
    v = Q.assess(r, t)
    assert not v.passed and "PARAMETERS NOT DETERMINED" in v.verdict_text


def test_a_fit_worse_than_nominal_fails():
    r = C.fit_target(TARGET, M.Measured(FREQ, simplex_H()), ["K_L"])
    worse = dataclasses.replace(r, cost_nominal=0.5 * r.cost, rms_nominal=0.5 * r.rms_residual)
    v = Q.assess(worse, TARGET)
    assert not v.passed and "WORSE THAN NOMINAL" in v.verdict_text
    assert any("worse than the nominal model" in f.text for f in v.findings)


# -- the command line ----------------------------------------------------------------------------

def _run(tmp_path, capsys, text, fit="K_L", extra=()):
    p = tmp_path / "m.csv"
    p.write_text(text)
    rc = main(["correlate", "--case", "rs25-simplex", "--measured", str(p), "--fit", fit,
               "--out", str(tmp_path / "o"), *extra])
    return rc, capsys.readouterr()


def test_command_on_the_simplex_case(tmp_path, capsys):
    """The most common use: the simplex model correlated end to end; its page is a correlation's,
    with the fit's verdict, units on every parameter and the number of frequencies in the file."""
    from verification.report import validate_results_json

    freq = np.geomspace(1.0, 40.0, 300)
    rc, out = _run(tmp_path, capsys, csv_text(freq, simplex_H(freq)))
    assert rc == 0, out.err
    assert "FIT WITHIN THE NOISE" in out.out and "K_L: 4.2" in out.out and "N/m" in out.out
    html = (tmp_path / "o" / "report.html").read_text()
    assert "<h1>MASV correlation report</h1>" in html and "FIT WITHIN THE NOISE" in html
    assert "ALL PASSED" not in html and "MASV verification report" not in html
    doc = json.loads((tmp_path / "o" / "results.json").read_text())
    validate_results_json(doc)
    case = doc["cases"][0]
    assert case["settings"]["n_frequencies"] == 300
    table = case["tables"]["fitted parameters (95 % intervals from the Jacobian)"]
    assert [r[:2] for r in table["rows"]] == [["K_L", "N/m"]]
    assert (tmp_path / "o" / "report.txt").read_text().startswith("MASV correlation report")


def test_command_warns_zero_width_intervals_on_noise_free_data(tmp_path, capsys):
    rc, out = _run(tmp_path, capsys, csv_text(FREQ, simplex_H(noise=0.0)))
    assert rc == 0, out.err
    assert "zero width" in out.out and "EXACT FIT" in out.out


def test_command_fails_a_parameter_at_its_bound(tmp_path, capsys):
    """K_L = 8 x nominal lies beyond the search range (up to 5 x): the fit stops at the bound."""
    rc, out = _run(tmp_path, capsys, csv_text(FREQ, simplex_H(K_L=8 * LOAD.K_L)))
    assert rc == 1
    assert "upper bound" in out.out and "PARAMETERS AT A BOUND" in out.out


def test_command_fails_a_systematic_misfit(tmp_path, capsys):
    """J_n alone cannot move the load resonance and the pendulum mode the way a changed K_L does."""
    rc, out = _run(tmp_path, capsys, csv_text(FREQ, simplex_H()), fit="J_n")
    assert rc == 1 and "SYSTEMATIC MISFIT" in out.out


def test_command_warns_phase_in_radians_labelled_degrees(tmp_path, capsys):
    text = csv_text(FREQ, simplex_H(), phase="rad").replace("phase_rad", "phase_deg")
    rc, out = _run(tmp_path, capsys, text)
    assert "looks like radians" in out.out and "phase_rad" in out.out


def test_command_on_data_no_parameter_explains(tmp_path, capsys):
    """A flat 1 m/A at five frequencies up to 950 Hz: K_L cannot bend it, so its interval spans
    more than the numbers hold: undetermined (exit 1, never an internal error)."""
    text = "freq_hz,magnitude,phase_deg\n1,1,0\n1.1,1,0\n150,1,0\n340,1,0\n950,1,0\n"
    rc, out = _run(tmp_path, capsys, text)
    assert rc == 1, out.err
    assert "PARAMETERS NOT DETERMINED" in out.out and "(undetermined)" in out.out


def test_command_warns_a_magnitude_far_from_the_model(tmp_path, capsys):
    """Data in mm/A without a stated unit read as m/A: 1000 times the model, +60 dB."""
    rc, out = _run(tmp_path, capsys, csv_text(FREQ, simplex_H(), scale=1e-3))
    assert "+60 dB from the nominal model" in out.out


# -- a FEM case ----------------------------------------------------------------------------------

@pytest.fixture(scope="module")
def fem():
    from verification import formulations as F
    from verification.cases import load_case

    case = load_case("single-engine")
    st = dataclasses.replace(case.settings(True), maxh=0.3, cb_modes=8)
    f = F.build(case, st, exudyn=False, kinematics=False)
    return C.fem_target(f.modal, f.hardware, f.settings, f.hardware.actuators[0].name)


@pytest.mark.slow
def test_fem_K_L_scale_recovered_in_every_form_and_unit(fem, tmp_path):
    freq = np.geomspace(3.0, 25.0, 150)
    rng = np.random.default_rng(7)
    H = fem.response(freq, {"K_L_scale": 1.3}) * (1 + 0.02 * (rng.standard_normal(150) + 1j * rng.standard_normal(150)))
    fits = {k: C.fit_target(fem, m, ["K_L_scale"]) for k, m in _forms(tmp_path, freq, H).items()}
    ref = fits["linear"]
    assert abs(np.log(ref.values["K_L_scale"] / 1.3)) < 3 * _se(ref, "K_L_scale")
    assert ref.rms_residual == pytest.approx(0.02, rel=0.25)
    for k, r in fits.items():
        assert r.values["K_L_scale"] == pytest.approx(ref.values["K_L_scale"], rel=1e-8), k


@pytest.mark.slow
def test_command_on_a_fem_case_in_inches_per_milliampere(tmp_path, capsys):
    """End to end on the quick single-engine case: an Excel-style file (UTF-8 BOM, semicolons,
    blanks, a units line in in/mA) of data with K_L_scale = 1.3 gives K_L_scale back within its
    interval, and the same data with a dB column named 'magnitude' are refused (exit 2) before the fit."""
    from verification import formulations as F
    from verification.cases import load_case

    case = load_case("single-engine")
    f = F.build(case, case.settings(True), exudyn=False, kinematics=False)
    t = C.fem_target(f.modal, f.hardware, f.settings, f.hardware.actuators[0].name)
    freq = np.geomspace(3.0, 25.0, 200)
    rng = np.random.default_rng(11)
    H = t.response(freq, {"K_L_scale": 1.3}) * (1 + 0.02 * (rng.standard_normal(200) + 1j * rng.standard_normal(200)))
    p = tmp_path / "m.csv"
    p.write_bytes(b"\xef\xbb\xbf" + ("# units: in/mA\n" + csv_text(freq, H, scale=25.4, sep="; ")
                                     .replace("freq_hz,magnitude,phase_deg", "Freq Hz; Magnitude; Phase [deg]")).encode())
    argv = ["correlate", "--case", "single-engine", "--quick", "--measured", str(p), "--fit", "K_L_scale"]
    assert main(argv + ["--out", str(tmp_path / "o")]) == 0
    doc = json.loads((tmp_path / "o" / "results.json").read_text())
    row = doc["cases"][0]["tables"]["fitted parameters (95 % intervals from the Jacobian)"]["rows"][0]
    assert row[0] == "K_L_scale" and row[4] < 1.3 < row[5], row
    capsys.readouterr()
    p.write_text(csv_text(freq, H, "magnitude_db").replace("magnitude_db", "magnitude"))
    assert main(argv + ["--out", str(tmp_path / "o2")]) == 2
    assert "magnitude_db" in capsys.readouterr().err and not (tmp_path / "o2").exists()
