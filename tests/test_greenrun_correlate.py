"""Issue 14: correlation honesty and the `masv correlate` command.

"Measured" data: the Exudyn model with a gimbal bearing the fit is not told (K_b = 2e7 N m/rad,
its gimbal block 20 kg / 1 kg m^2), linearised, plus seeded 2 % complex noise.  The MASV fit of
(bearing_stiffness, K_L_scale) must bracket the truth within its own 95 % intervals, and the
intervals must shrink with four times the data.
"""
from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from fem_models.hardware.nonlinear import BearingElasticity, Nonlinear
from masv import signals as sig
from masv.frequency import balanced_frequency_response
from verification import correlate as C
from verification import formulations as F
from verification.cases import load_case

K_B = 2.0e7


@pytest.fixture(scope="module")
def setup():
    case = load_case("single-engine")
    # undamped, as the fit was designed: MASV's bearing flexibility sits in its residual, which the
    # Kelvin-Voigt residual of a damped case damps with beta while the Exudyn bearing has no such loss
    # (a bias of the fit left open, issue 10)
    st = dataclasses.replace(case.settings(True), maxh=0.3, cb_modes=8,
                             damping=dataclasses.replace(case.settings(True).damping, zeta=0.0))
    f = F.build(case, st, exudyn=False, kinematics=False)
    # without the shipped gimbal springs (issue 10): MASV's bearing model (a residual stroke
    # flexibility, verification.describing_model) has no path for K_n across the bearing, while in
    # Exudyn K_n ties the structure to the engine past the gimbal block; the fit is tested on the
    # bearing alone
    def free(engines):
        return tuple(dataclasses.replace(e, K_n=np.zeros((3, 3)), D_n=np.zeros((3, 3))) for e in engines)
    f = dataclasses.replace(f, hardware=dataclasses.replace(f.hardware, engines=free(f.hardware.engines)),
                            modal=dataclasses.replace(f.modal, engines=free(f.modal.engines)))
    hw = dataclasses.replace(f.hardware, nonlinear=Nonlinear(bearing=BearingElasticity(K_B, 20.0, 1.0)))
    from multibody.exudyn_model import build_exudyn_model   # (formulations.build_exudyn switches the options off)
    ss = F.linearise(build_exudyn_model(f.mesh, hw, n_modes=st.cb_modes, static_modes=st.static_modes,
                                        **F.exudyn_damping(f.damping))).ss
    return f, ss


def _measured(ss, actuator, n, seed):
    i = list(ss.input_labels).index(sig.command(actuator))
    o = list(ss.output_labels).index(sig.actuator_signal("x_a", actuator))
    fr = np.geomspace(3.0, 25.0, n)
    H = balanced_frequency_response(np.asarray(ss.A), np.asarray(ss.B)[:, [i]], np.asarray(ss.C)[[o]],
                                    np.asarray(ss.D)[[o]][:, [i]], fr).ravel()
    rng = np.random.default_rng(seed)
    return C.Measured(fr, H * (1 + 0.02 * (rng.standard_normal(n) + 1j * rng.standard_normal(n))))


@pytest.mark.slow
def test_fit_recovers_hidden_bearing_within_its_intervals_and_they_shrink(setup):
    f, ss = setup
    a = f.hardware.actuators[0].name
    widths = []
    for n in (30, 120):
        r = C.fit(f.modal, f.hardware, f.settings, a, _measured(ss, a, n, seed=n), ["bearing_stiffness", "K_L_scale"])
        lo, hi = r.ci95["bearing_stiffness"]
        assert lo < K_B < hi
        lo_s, hi_s = r.ci95["K_L_scale"]
        assert lo_s < 1.0 < hi_s
        assert r.rms_residual == pytest.approx(0.02, rel=0.3)      # the noise level, not model error
        widths.append((np.log(hi / lo), np.log(hi_s / lo_s)))
    assert widths[1][0] < 0.75 * widths[0][0] and widths[1][1] < 0.75 * widths[0][1]


@pytest.mark.slow
def test_csv_and_uff_round_trip(tmp_path, setup):
    _, ss = setup
    m = _measured(ss, "E1-pitch", 20, seed=3)
    p = tmp_path / "m.csv"
    p.write_text("freq_hz,magnitude,phase_deg\n" + "".join(
        f"{float(f)!r},{float(abs(h))!r},{float(np.degrees(np.angle(h)))!r}\n" for f, h in zip(m.freq_hz, m.H)))
    np.testing.assert_allclose(C.read_measured(p).H, m.H, rtol=1e-12)
    u = tmp_path / "m.uff"
    C.write_uff(u, m)
    back = C.read_measured(u)
    np.testing.assert_allclose(back.freq_hz, m.freq_hz, rtol=5e-6)     # ASCII UFF 58: %13.5e, 6 digits
    np.testing.assert_allclose(np.abs(back.H / m.H - 1), 0, atol=1e-5)


@pytest.mark.parametrize("argv, field", [
    (["--fit", "K_L_scale,stiffnesss"], "fit"),
    (["--fit", "K_L_scale", "--actuator", "E9"], "--actuator"),
])
def test_correlate_bad_input_exits_2_naming_the_field(tmp_path, capsys, argv, field):
    from verification.cli import main

    p = tmp_path / "m.csv"
    p.write_text("freq_hz,real,imag\n" + "".join(f"{f},{1.0 / f},0.1\n" for f in range(1, 20)))
    rc = main(["correlate", "--case", "single-engine", "--measured", str(p), "--out", str(tmp_path / "o")] + argv)
    assert rc == 2
    assert field in capsys.readouterr().err


def test_bad_measured_file_names_the_column(tmp_path):
    p = tmp_path / "m.csv"
    p.write_text("freq_hz,real,imag\n1,1,0\n2,x,0\n3,1,0\n")
    with pytest.raises(Exception) as e:
        C.read_measured(p)
    assert "real" in str(e.value)
