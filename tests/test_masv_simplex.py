"""Simplex model (paper Section 2): closed forms and limits (V2)."""
import math

import control
import numpy as np
import pytest

from masv.params import ActuatorParams, RigidLoad, rs25_reference, total_stiffness
from masv.simplex import load_resonance_frequency_hz, pendulum_frequency_hz, simplex_model


def test_reference_calibration_matches_spec_section_5():
    a, load = rs25_reference()
    # f_L = sqrt(K_L R^2 / J_n) / 2 pi with K_L = 5.7e7, R = 0.75, J_n = 9000  ->  9.4994 Hz
    assert load_resonance_frequency_hz(load) == pytest.approx(math.sqrt(5.7e7 * 0.5625 / 9000) / (2 * math.pi), rel=1e-15)
    assert load_resonance_frequency_hz(load) == pytest.approx(9.5, abs=0.01)
    K_T = 1 / (1 / 5.7e7 + 1 / 1.2e8)
    assert pendulum_frequency_hz(a, load) == pytest.approx(math.sqrt(K_T * 0.5625 / 9000) / (2 * math.pi), rel=1e-15)
    assert a.position_loop_gain == pytest.approx(20.0, rel=1e-14)
    omega_p = 2 * math.pi * pendulum_frequency_hz(a, load)
    assert a.dpf_dashpot == pytest.approx(K_T / omega_p, rel=1e-14)


def test_gimbal_stiffness_enters_both_closed_forms():
    a, load = rs25_reference()
    l2 = load.replace(K_n=2.0e5)
    K_T = total_stiffness(l2.K_L, a.K_ac)
    assert pendulum_frequency_hz(a, l2) == pytest.approx(math.sqrt((K_T * 0.5625 + 2e5) / 9000) / (2 * math.pi))
    assert load_resonance_frequency_hz(l2) == pytest.approx(math.sqrt((5.7e7 * 0.5625 + 2e5) / 9000) / (2 * math.pi))


def test_piston_transfer_zeros_are_the_load_resonance():
    """x_a/x_i zeros: J s^2 + D s + K_n + K_L R^2 = 0 (from Eqs. 7 and 8), so the closed-loop piston
    transfer has its antiresonance at omega_L exactly when D_n = 0 (paper Section 2, Thompson)."""
    a, load = rs25_reference()
    sys = simplex_model(a, load)
    z = control.zeros(sys[1, 0])
    w_L = 2 * math.pi * load_resonance_frequency_hz(load)
    osc = z[np.abs(z.imag) > 1]
    assert osc.size == 2
    np.testing.assert_allclose(np.abs(osc), w_L, rtol=1e-9)
    assert np.max(np.abs(osc.real)) < 1e-9 * w_L
    # the remaining zero is the DPF washout -1/tau_d
    real = z[np.abs(z.imag) <= 1]
    np.testing.assert_allclose(real, -1 / a.tau_d, rtol=1e-9)


def test_dc_gain_is_torque_motor_over_feedback():
    """At steady state u = 0 and z_d' = 0, so k_tm i_c = k_fb x_a and beta = x_a / R."""
    a, load = rs25_reference()
    sys = simplex_model(a, load)
    dc = control.dcgain(sys)
    assert dc[1, 0] == pytest.approx(a.k_tm / a.k_fb, rel=1e-12)
    assert dc[0, 0] == pytest.approx(a.k_tm / a.k_fb / load.R, rel=1e-12)


def test_ideal_actuator_limit_is_a_first_order_lag():
    """Rigid oil and load, no DPF and a very fast valve: x_a/i_c -> (k_tm/k_fb) / (1 + s A_p/(k_v k_fb))."""
    a, load = rs25_reference()
    a = a.replace(K_ac=1e14, k_d=0.0, omega_v=2 * math.pi * 1e5)
    load = load.replace(K_L=1e14)
    sys = simplex_model(a, load)
    poles = np.linalg.eigvals(sys.A)
    # without DPF the washout state z_d only integrates the force: its pole -1/tau_d is decoupled
    assert np.min(np.abs(poles + 1 / a.tau_d)) < 1e-9
    servo = poles[np.argmin(np.abs(poles + a.position_loop_gain))]
    assert servo.real == pytest.approx(-a.position_loop_gain, rel=1e-3)
    assert abs(servo.imag) < 1e-6
    # and it is the only pole below the load/valve dynamics besides the washout
    slow = poles[np.abs(poles) < 1e3]
    assert slow.size == 2


def test_state_names_and_signals():
    a, load = rs25_reference()
    sys = simplex_model(a, load)
    assert sys.state_labels == ["x_i", "z_d", "Q", "z_v", "beta", "beta_dot"]
    assert sys.input_labels == ["i_c"] and sys.output_labels == ["beta", "x_a"]


@pytest.mark.parametrize("field,value", [("A_p", -1.0), ("K_ac", 0.0), ("omega_v", float("nan")),
                                          ("k_d", -1e-10), ("tau_d", float("inf"))])
def test_bad_actuator_fields_are_named(field, value):
    a, _ = rs25_reference()
    kw = dict(a.__dict__)
    kw[field] = value
    with pytest.raises(ValueError, match=field):
        ActuatorParams(**kw)


@pytest.mark.parametrize("field,value", [("J_n", 0.0), ("R", -0.75), ("K_L", float("nan")), ("D_n", -1.0)])
def test_bad_load_fields_are_named(field, value):
    kw = dict(J_n=9e3, R=0.75, K_L=5.7e7)
    kw[field] = value
    with pytest.raises(ValueError, match=field):
        RigidLoad(**kw)
