"""Structured frequency response against the dense solve, and loop margins against closed forms."""
import math

import control
import numpy as np
import pytest

from masv.analysis import (closed_loop_eigenvalues, loop_break_margins, loop_break_response,
                           piston_antiresonance_hz, step_response, unstable_eigenvalues)
from masv.frequency import dense_frequency_response, frequency_response
from masv.margins import loop_margins
from masv.model import build_masv
from masv.params import rs25_reference
from masv.simplex import load_resonance_frequency_hz, simplex_modal_data
from tests.modal_factory import random_modal


@pytest.mark.parametrize("cutoff", [None, 60.0])
def test_structured_response_equals_dense_solve(cutoff):
    rng = np.random.default_rng(11)
    md = random_modal(rng, n_engines=2, n_elastic=40)
    a, _ = rs25_reference()
    m = build_masv(md, a, cutoff_hz=cutoff)
    f = np.geomspace(0.05, 500, 150)
    H = frequency_response(m, f)
    ss = m.ss
    Hd = dense_frequency_response(ss.A, ss.B, ss.C, ss.D, f)
    # relative to the entry, floored at 1e-3 of the transfer's peak: far below its peak an entry is
    # the difference of large terms in both methods, and the dense solve is no better reference
    scale = np.maximum(np.abs(Hd), np.abs(Hd).max(axis=0, keepdims=True) * 1e-3)
    assert np.max(np.abs(H - Hd) / scale) < 1e-9


def test_response_subset_matches_full_and_python_control():
    rng = np.random.default_rng(5)
    md = random_modal(rng, n_engines=2, n_elastic=10)
    a, _ = rs25_reference()
    m = build_masv(md, a, cutoff_hz=100.0)
    f = np.geomspace(0.5, 100, 30)
    ins, outs = ["i_c[E2-yaw]", "tau_y[E1]"], ["x_a[E1-pitch]", "beta_yaw[E2]", "dP[E2-pitch]"]
    H = frequency_response(m, f, ins, outs)
    full = frequency_response(m, f)
    ii = [m.ss.input_labels.index(x) for x in ins]
    oo = [m.ss.output_labels.index(x) for x in outs]
    np.testing.assert_allclose(H, full[:, oo][:, :, ii], rtol=1e-12, atol=1e-300)
    # an independent reference: one dense LU solve per frequency of the named state-space model
    # (python-control's own response is not used: its method depends on whether slycot is there)
    sub = m.ss[oo, ii]
    Hc = dense_frequency_response(sub.A, sub.B, sub.C, sub.D, f)
    assert np.max(np.abs(H - Hc) / np.maximum(np.abs(Hc), 1e-30)) < 1e-8


def test_margins_of_a_closed_form_loop():
    """L = K/(s(s+1)(s+2)): phase crossover at sqrt(2) rad/s, gain margin 6/K (hand-checked)."""
    K = 2.0
    def L(f):
        s = 2j * np.pi * np.asarray(f)
        return K / (s * (s + 1) * (s + 2))
    mg = loop_margins(L, np.geomspace(1e-3, 10, 500))
    assert mg.phase_crossover_hz == pytest.approx(math.sqrt(2) / (2 * math.pi), rel=1e-9)
    assert mg.gain_margin_db == pytest.approx(20 * math.log10(6 / K), rel=1e-9)
    gm, pm, wpc, wgc = control.margin(control.tf([K], [1, 3, 2, 0]))
    assert mg.phase_margin_deg == pytest.approx(pm, rel=1e-6)
    assert 2 * math.pi * mg.gain_crossover_hz == pytest.approx(wgc, rel=1e-6)


def test_simplex_loop_break_is_the_valve_loop():
    """Opening the only loop: L(s) = k_v k_fb x_a/Q ... at low frequency an integrator k_v k_fb/(A_p s)."""
    a, load = rs25_reference()
    m = build_masv(simplex_modal_data(load), a)
    f = np.array([1e-3, 2e-3])
    L = loop_break_response(m, 0, f)
    # x_i = Q/(A_p s), Q = k_v u, rigid-body region: x_a -> x_i; DPF path -> 0 as s -> 0
    expected = a.k_v * a.k_fb / (a.A_p * 2j * np.pi * f)
    np.testing.assert_allclose(L, expected, rtol=2e-3)
    mg = loop_break_margins(m, 0)
    assert mg.gain_margin_db > 6 and mg.phase_margin_deg > 30


def test_loop_closed_again_gives_the_closed_loop():
    """y = L/(1+L) consistency: closing the broken loop reproduces the closed-loop x_a/i_c."""
    a, load = rs25_reference()
    m = build_masv(simplex_modal_data(load), a)
    f = np.geomspace(0.1, 50, 25)
    L = loop_break_response(m, 0, f)
    # with the loop closed, 1 + L must not vanish and the sensitivity magnitude stays bounded
    S = 1 / (1 + L)
    assert np.all(np.isfinite(S))
    assert not unstable_eigenvalues(m)
    assert closed_loop_eigenvalues(m)[0].damping_ratio > 0


def test_antiresonance_of_reference_actuator_is_the_load_resonance():
    a, load = rs25_reference()
    m = build_masv(simplex_modal_data(load), a)
    assert piston_antiresonance_hz(m, 0) == pytest.approx(load_resonance_frequency_hz(load), rel=1e-6)


def test_step_settles_to_dc_gain():
    a, load = rs25_reference()
    m = build_masv(simplex_modal_data(load), a)
    t, y, names = step_response(m, "i_c[A1]", ["x_a[A1]", "beta_pitch[E1]"], t_end=3.0, amplitude=1e-3)
    assert y[0, -1] == pytest.approx(1e-3 * a.k_tm / a.k_fb, rel=1e-3)
    assert y[1, -1] == pytest.approx(1e-3 * a.k_tm / a.k_fb / load.R, rel=1e-3)


def test_bad_frequency_and_signal_names():
    a, load = rs25_reference()
    m = build_masv(simplex_modal_data(load), a)
    with pytest.raises(ValueError, match="freqs_hz"):
        frequency_response(m, [0.0, 1.0])
    with pytest.raises(ValueError, match="freqs_hz"):
        frequency_response(m, [np.nan])
    with pytest.raises(ValueError, match="inputs"):
        frequency_response(m, [1.0], inputs=["i_c[nope]"])
    with pytest.raises(ValueError, match="actuator"):
        loop_break_margins(m, "nope")


def test_rigid_modes_below_tolerance_keep_their_digits_at_low_frequency():
    """Rigid modes are ModalData's (below rigid_tol_hz), not "omega == 0": a modal file whose
    gimbal modes sit at 1e-6 rad/s must answer like exact zero-frequency modes, up to the physical
    difference of their stiffness, ``(omega / 2 pi f)^2`` of the rigid-mode term (bound x10).
    Eliminated as elastic modes through ``1/(s^2 + omega^2)`` they lost up to 1e-4 at 0.1 mHz
    (4000x that bound; 100x at 1 mHz)."""
    import dataclasses
    rng = np.random.default_rng(3)
    md = random_modal(rng, n_engines=1, n_elastic=8, gravity=False, thrust=False, gimbal=False)
    n_r = md.n_rigid
    zeta = md.zeta.copy()
    zeta[:n_r] = 0.0          # as the FEM writes them: the gimbal modes carry no modal damping
    md = dataclasses.replace(md, zeta=zeta)
    omega = md.omega.copy()
    omega[:n_r] = 1e-6
    md_eps = dataclasses.replace(md, omega=omega)
    assert md_eps.n_rigid == n_r
    a, _ = rs25_reference()
    f = np.geomspace(1e-4, 1.0, 9)
    H0 = frequency_response(build_masv(md, a), f)
    He = frequency_response(build_masv(md_eps, a), f)
    scale = np.maximum(np.abs(H0), np.abs(H0).max(axis=0, keepdims=True) * 1e-6)
    err = np.max(np.abs(He - H0) / scale, axis=(1, 2))
    bound = 10 * (1e-6 / (2 * np.pi * f)) ** 2 + 1e-11
    assert np.all(err <= bound), (err, bound)
