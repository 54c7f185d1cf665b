"""Issue 14: correlation honesty and the `masv correlate` command.

"Measured" data: the Exudyn model with a gimbal bearing the fit is not told (K_b = 2e7 N m/rad,
its gimbal block 20 kg / 1 kg m^2), linearised, plus seeded 2 % complex noise.  The MASV fit of
(bearing_stiffness, K_L_scale) must bracket the truth within its own intervals, and the intervals
must shrink with four times the data; with the structural damping on (the default) and off.
"""
from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from scipy import stats

from fem_models.hardware.nonlinear import BearingElasticity, Nonlinear
from masv import signals as sig
from masv.frequency import balanced_frequency_response
from verification import correlate as C
from verification import formulations as F
from verification.cases import load_case

K_B = 2.0e7


@pytest.fixture(scope="module", params=["damped", "undamped"])
def setup(request):
    case = load_case("single-engine")
    # damped (the default, C = beta K_struct): MASV's bearing flexibility sits in its Kelvin-Voigt
    # residual R_res / (1 + s beta) and the Exudyn bearing has the same loss, D_b + beta K_b
    # (multibody.nonlinear); before that the damped fit was biased.  Undamped as a control.
    st = dataclasses.replace(case.settings(True), maxh=0.3, cb_modes=8)
    if request.param == "undamped":
        st = dataclasses.replace(st, damping=dataclasses.replace(st.damping, zeta=0.0))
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
    """The hidden K_b and K_L scale lie within 3 standard errors of the fit at every record length,
    within the 95 % intervals at the longest (where a bias would show most: the intervals shrink
    like 1/sqrt(n), a bias does not), and the intervals shrink with more data.  (A single 95 %
    interval misses one time in 20 by design: damped, n = 120 misses by 2.1 and 2.3 standard
    errors on the two correlated parameters; at n = 480 the errors are 0.3 and 0.4 of them.)"""
    f, ss = setup
    a = f.hardware.actuators[0].name
    widths = []
    for n in (30, 120, 480):
        r = C.fit(f.modal, f.hardware, f.settings, a, _measured(ss, a, n, seed=n), ["bearing_stiffness", "K_L_scale"])
        t95 = stats.t.ppf(0.975, r.n - 2)
        for name, truth in (("bearing_stiffness", K_B), ("K_L_scale", 1.0)):
            lo, hi = r.ci95[name]
            se = np.log(hi / lo) / (2 * t95)                      # the intervals are symmetric in log space
            assert abs(np.log(r.values[name] / truth)) < 3 * se, (n, name, r.values[name], (lo, hi))
            if n == 480:
                assert lo < truth < hi, (name, r.values[name], (lo, hi))
        assert r.rms_residual == pytest.approx(0.02, rel=0.3)      # the noise level, not model error
        widths.append([np.log(r.ci95[k][1] / r.ci95[k][0]) for k in ("bearing_stiffness", "K_L_scale")])
    w = np.array(widths)
    assert np.all(w[1:] < 0.75 * w[:-1])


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
