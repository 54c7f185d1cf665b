"""Correlation honesty and the `masv correlate` command.

"Measured" data: the Exudyn model of the shipped hardware (gimbal springs K_n/D_n on) with a
gimbal bearing the fit is not told (K_b = 2e7 N m/rad, its gimbal block 20 kg / 1 kg m^2),
linearised, plus seeded 2 % complex noise.  The MASV fit of (bearing_stiffness, K_L_scale), the
bearing as the gimbal block node (verification.correlate.apply), must bracket the truth within its
own intervals, the intervals must shrink with four times the data, and the seed-averaged estimate
must show no bias; with the structural damping on (the default) and off.  Without Exudyn: the
limits of the bearing form (K_b -> inf, the block's static limit, the block inertia).
"""
from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from scipy import stats

from fem_models.hardware.nonlinear import BearingElasticity, Nonlinear
from masv import signals as sig
from masv.frequency import balanced_frequency_response, frequency_response
from verification import correlate as C
from verification import formulations as F
from verification.cases import load_case

K_B = 2.0e7
BAND = np.geomspace(3.0, 25.0, 40)


def _settings(damping: str, cutoff_hz: float | None = None):
    case = load_case("single-engine")
    # eigenmodes only: the describing model's gimbal block node (verification/describing_model.py) is
    # built for them; with the gimbal residual vectors (SPEC 4.6) the block-node fit of a hidden K_b
    # is 0.46 % low, just outside its 95 % interval (measured): the block topology is not yet carried
    # over to the vectors
    st = dataclasses.replace(case.settings(True), maxh=0.3, cb_modes=8, gimbal_residual=False)
    if cutoff_hz is not None:
        st = dataclasses.replace(st, cutoff_hz=cutoff_hz)
    if damping == "undamped":
        st = dataclasses.replace(st, damping=dataclasses.replace(st.damping, zeta=0.0))
    return case, st


@pytest.fixture(scope="module", params=["damped", "undamped"])
def setup(request):
    # damped (the default, C = beta K_struct): the bearing's loss is beta K_b in both formulations
    # (multibody.nonlinear.gimbal_host; the block node's Kelvin-Voigt static mode).  The gimbal
    # springs are the shipped ones.  f_c = 1000 Hz rather than the case's 250 Hz: without any
    # bearing, MASV at 250 Hz differs from Exudyn by 1.1e-3 RMS in this band (undamped, K_n on;
    # 3.4e-4 at 1000 Hz), which at n = 480 biases K_b by +1.8 % (0.9 standard errors, measured on
    # noise-free data): the formulations' agreement, not the bearing model, and not what this
    # test is about (docs/guide/correlate.md).
    case, st = _settings(request.param, cutoff_hz=1000.0)
    f = F.build(case, st, exudyn=False, kinematics=False)
    assert np.any(f.hardware.engines[0].K_n != 0) and np.any(f.modal.engines[0].K_n != 0)   # springs on
    hw = dataclasses.replace(f.hardware, nonlinear=Nonlinear(bearing=BearingElasticity(K_B, 20.0, 1.0)))
    from multibody.exudyn_model import (
        build_exudyn_model,  # (formulations.build_exudyn switches the options off)
    )
    ss = F.linearise(build_exudyn_model(f.mesh, hw, n_modes=st.cb_modes, static_modes=st.static_modes,
                                        **F.exudyn_damping(f.damping))).ss
    return f, ss, request.param


def _measured(ss, actuator, n, seed):
    i = list(ss.input_labels).index(sig.command(actuator))
    o = list(ss.output_labels).index(sig.actuator_signal("x_a", actuator))
    fr = np.geomspace(3.0, 25.0, n)
    H = balanced_frequency_response(np.asarray(ss.A), np.asarray(ss.B)[:, [i]], np.asarray(ss.C)[[o]],
                                    np.asarray(ss.D)[[o]][:, [i]], fr).ravel()
    rng = np.random.default_rng(seed)
    return C.Measured(fr, H * (1 + 0.02 * (rng.standard_normal(n) + 1j * rng.standard_normal(n))))


def _errors(r):
    """(log error / standard error) of the two fitted parameters against the truth, and the fit's widths."""
    t95 = stats.t.ppf(0.975, r.n - 2)
    z, w = [], []
    for name, truth in (("bearing_stiffness", K_B), ("K_L_scale", 1.0)):
        lo, hi = r.ci95[name]
        se = np.log(hi / lo) / (2 * t95)                      # the intervals are symmetric in log space
        z.append(np.log(r.values[name] / truth) / se)
        w.append(np.log(hi / lo))
    return np.array(z), np.array(w)


@pytest.mark.slow
def test_fit_recovers_hidden_bearing_within_its_intervals_and_they_shrink(setup):
    """The hidden K_b and K_L scale lie within 3 standard errors of the fit at every record length
    and the intervals shrink with more data.  At the longest (where a bias would show most: the
    intervals shrink like 1/sqrt(n), a bias does not), over 8 noise seeds: at most 2 of the 8 fits
    miss their own 95 % intervals (expected 0.4; P(>= 3) = 0.6 % for an honest fit), and the
    seed-averaged log estimate brackets the truth within its 95 % interval (t_{0.975,7} standard
    errors of the mean): no bias.  A single draw misses one time in 20 by design (damped, seed
    480 misses by 2.1 and 2.4 standard errors on the two correlated parameters, with the block
    node and with the old form alike: at c = 0 they are the same model)."""
    f, ss, damping = setup
    a = f.hardware.actuators[0].name
    widths = []
    for n in (30, 120, 480):
        r = C.fit(f.modal, f.hardware, f.settings, a, _measured(ss, a, n, seed=n), ["bearing_stiffness", "K_L_scale"])
        assert r.bearing_model == (C.NODE if damping == "damped" else C.QUASI_STATIC)
        z, w = _errors(r)
        assert np.all(np.abs(z) < 3), (n, r.values, r.ci95)
        assert r.rms_residual == pytest.approx(0.02, rel=0.3)      # the noise level, not model error
        widths.append(w)
    w = np.array(widths)
    assert np.all(w[1:] < 0.75 * w[:-1])
    zs = np.array([_errors(C.fit(f.modal, f.hardware, f.settings, a, _measured(ss, a, 480, seed=1000 + k),
                                 ["bearing_stiffness", "K_L_scale"]))[0] for k in range(8)])
    assert np.sum(np.any(np.abs(zs) > stats.t.ppf(0.975, 2 * 480 - 2), axis=1)) <= 2, zs
    assert np.all(np.abs(zs.mean(axis=0)) * np.sqrt(len(zs)) < stats.t.ppf(0.975, len(zs) - 1)), zs


C_BLOCK = 3.0e5     # N m s/rad: a viscous friction law on Exudyn's gimbal block (friction's equivalent damper)


@pytest.fixture(scope="module")
def with_damper(setup):
    """The same hardware with a linear damper c on Exudyn's gimbal block (``GimbalFriction(0, ., c)``:
    Exudyn's friction acts between the structure and the block, multibody.nonlinear), linearised."""
    from fem_models.hardware.nonlinear import GimbalFriction
    from multibody.exudyn_model import build_exudyn_model

    f, _, damping = setup
    hw = dataclasses.replace(f.hardware, nonlinear=Nonlinear(bearing=BearingElasticity(K_B, 20.0, 1.0),
                                                             friction=GimbalFriction(0.0, 1e-3, C_BLOCK)))
    ss = F.linearise(build_exudyn_model(f.mesh, hw, n_modes=f.settings.cb_modes, static_modes=f.settings.static_modes,
                                        **F.exudyn_damping(f.damping))).ss
    # the fit is told the block (its inertia and mass: the hardware's [nonlinear.bearing]), not K_b
    told = dataclasses.replace(f.hardware, nonlinear=Nonlinear(bearing=BearingElasticity(1e9, 20.0, 1.0)))
    return f, told, ss, damping


@pytest.mark.slow
def test_fit_recovers_hidden_bearing_and_block_damper(with_damper, monkeypatch):
    """Hidden K_b, K_L scale and a damper c on the gimbal block, gimbal springs on: the fit of the
    three with the block node (damped: its Kelvin-Voigt static mode; undamped: the told block,
    J_b = 1 kg m^2, is a dynamic mode at 712 Hz < f_c) lies within 3 standard errors at every n and
    within the 95 % intervals at n = 480, at the noise level, with shrinking intervals.  The old
    placement (bearing in R_res, the damper on the engine: 4.5x the block damper's notch shift)
    cannot fit the same data: its residual is many times the noise."""
    f, told, ss, damping = with_damper
    a = f.hardware.actuators[0].name
    names = ["bearing_stiffness", "K_L_scale", "gimbal_damping"]
    truth = {"bearing_stiffness": K_B, "K_L_scale": 1.0, "gimbal_damping": C_BLOCK}
    widths = []
    for n in (30, 120, 480):
        r = C.fit(f.modal, told, f.settings, a, _measured(ss, a, n, seed=n), names)
        assert r.bearing_model == C.NODE
        t = stats.t.ppf(0.975, r.n - len(names))
        for name in names:
            lo, hi = r.ci95[name]
            se = np.log(hi / lo) / (2 * t)
            assert abs(np.log(r.values[name] / truth[name])) < 3 * se, (damping, n, name, r.values[name], (lo, hi))
            if n == 480:
                assert lo < truth[name] < hi, (damping, name, r.values[name], (lo, hi))
        assert r.rms_residual == pytest.approx(0.02, rel=0.3)
        widths.append([np.log(r.ci95[k][1] / r.ci95[k][0]) for k in names])
    w = np.array(widths)
    assert np.all(w[1:] < 0.75 * w[:-1])
    monkeypatch.setattr(C, "bearing_model", lambda *args, **kw: C.QUASI_STATIC)     # the old placement
    old = C.fit(f.modal, told, f.settings, a, _measured(ss, a, 120, seed=120), names)
    assert old.rms_residual > 5 * 0.02, old.values


@pytest.fixture(scope="module", params=["damped", "undamped"])
def masv_only(request):
    case, st = _settings(request.param)
    f = F.build(case, st, exudyn=False, kinematics=False)
    return f, request.param


def _H(f, values, hardware=None, modal=None):
    return C.model_response(f.modal if modal is None else modal, f.hardware if hardware is None else hardware,
                            f.settings, f.hardware.actuators[0].name, BAND, values)


def _springs_off(f):
    def off(engines):
        return tuple(dataclasses.replace(e, K_n=np.zeros((3, 3)), D_n=np.zeros((3, 3))) for e in engines)
    return dataclasses.replace(f, hardware=dataclasses.replace(f.hardware, engines=off(f.hardware.engines)),
                               modal=dataclasses.replace(f.modal, engines=off(f.modal.engines)))


def test_stiff_bearing_is_the_model_without_one(masv_only):
    """K_b -> inf: the block is the engine (delta -> 0), so the fitted model is the one without a
    bearing, and a fitted gimbal damper on the block is the same damper on the engine."""
    f, _ = masv_only
    np.testing.assert_allclose(_H(f, {"bearing_stiffness": 1e16}), _H(f, {}), rtol=1e-6)
    np.testing.assert_allclose(_H(f, {"bearing_stiffness": 1e16, "gimbal_damping": 3e4}),
                               _H(f, {"gimbal_damping": 3e4}), rtol=1e-6)


@pytest.mark.parametrize("springs", ["off", "on"])
def test_block_node_static_limit_is_the_old_series_bearing(masv_only, springs):
    """Without a damper on the block (c = 0, D_b = 0) the massless block's torque balance is
    A F = K_b delta: the engine gets the whole actuator torque and the stroke A^T A F / K_b more,
    which is the old form (a residual stroke flexibility, describing_model.with_bearing), with the
    gimbal springs off (the describing_model docstring's static limit) and on (K_n acts on the
    engine, which both forms drive alike)."""
    from verification.describing_model import with_bearing

    f, _ = masv_only
    if springs == "off":
        f = _springs_off(f)
    hb = dataclasses.replace(f.hardware, nonlinear=Nonlinear(bearing=C.bearing_of(f.hardware, K_B)))
    old = frequency_response(F.build_masv_model(with_bearing(f.modal, hb, K_B), f.hardware, f.settings), BAND,
                               [sig.command(f.hardware.actuators[0].name)],
                               [sig.actuator_signal("x_a", f.hardware.actuators[0].name)])[:, 0, 0]
    np.testing.assert_allclose(_H(f, {"bearing_stiffness": K_B}), old, rtol=1e-6)
    # and the bearing matters here: the notch moves (1/K = 1/K_L + 1/K_b)
    assert np.max(np.abs(old / _H(f, {}) - 1)) > 0.1


def test_default_block_inertia_does_not_change_the_fit(masv_only):
    """Without a [nonlinear.bearing] the fit's block has J_b = K_b / (2 pi 1e5 Hz)^2; the block mode
    is static, so the response does not depend on J_b: 100 times it (block at 1e4 Hz, still above
    f_c) gives the same x_a / i_c to 1e-6, with a fitted gimbal damper on the block too."""
    f, damping = masv_only
    J = K_B / (2 * np.pi * C.BLOCK_HZ) ** 2
    heavy = dataclasses.replace(f.hardware, nonlinear=Nonlinear(bearing=BearingElasticity(K_B, 1.0, 100 * J)))
    for v in ({"bearing_stiffness": K_B}, {"bearing_stiffness": K_B, "gimbal_damping": 3e4}):
        np.testing.assert_allclose(_H(f, v, hardware=heavy), _H(f, v), rtol=1e-6)
    assert C.bearing_model(f.modal, f.hardware, f.settings, {"bearing_stiffness": K_B}) == \
        (C.NODE if damping == "damped" else C.QUASI_STATIC)
    assert C.bearing_model(f.modal, f.hardware, f.settings, {"K_L_scale": 1.0}) is None


@pytest.mark.slow
def test_csv_and_uff_round_trip(tmp_path, setup):
    _, ss, _ = setup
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
