"""The Green Run: nonlinear elements against closed forms, describing functions, identification.

Closed forms: Coulomb oscillator decay 4 F_c / k per cycle; the dead-zone describing function
(Slotine & Li Eq. 5.17) and the cubic one against an independent quadrature; the bearing spring in
series with the load stiffness, 1/K = 1/(K_L r^2) + 1/K_b, in the notch of the linearised Exudyn
model; with zero-level friction the linearisation is unchanged (the connector adds nothing).
"""
from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from fem_models.configs import load_config
from fem_models.hardware import gimbal_torque_arm, hardware_from_dict
from fem_models.hardware.nonlinear import BearingElasticity, Deadband, GimbalFriction, LoadSpring, Nonlinear
from fem_models.structures import build_structure
from masv import describing
from masv.validation import ValidationError
from multibody.nonlinear import deadband, friction_torque, load_path_force

# -- describing functions -----------------------------------------------------------------------


@pytest.mark.parametrize("ratio", [0.05, 0.3, 0.7, 0.95])
def test_deadband_describing_function_against_quadrature(ratio):
    b = 1e-4
    A = b / ratio
    N = describing.numerical(lambda x, v: deadband(x, b), A, n=200_000)
    assert abs(N.imag) < 1e-9                       # single-valued: no phase
    assert describing.deadband_gain(A, b) == pytest.approx(N.real, abs=2e-6)


def test_deadband_limits():
    b = 2e-4
    assert describing.deadband_gain(b, b) == 0.0
    assert describing.deadband_gain(0.5 * b, b) == 0.0
    # large amplitude: N = 1 - 4 b / (pi A) + O((b/A)^3)
    A = 1e3 * b
    assert describing.deadband_gain(A, b, 3.0) == pytest.approx(3.0 * (1 - 4 * b / (math.pi * A)), rel=1e-8)


def test_cubic_and_coulomb_describing_functions_against_quadrature():
    k, k3, A = 1e8, -3e13, 1e-3
    N = describing.numerical(lambda x, v: k * x + k3 * x ** 3, A)
    assert describing.cubic_gain(A, k, k3) == pytest.approx(N.real, rel=1e-10)
    Tc, th, w = 500.0, 2e-3, 2 * math.pi * 8
    N = describing.numerical(lambda x, v: Tc * math.copysign(1.0, v), th, w, n=400_000)
    assert describing.coulomb_damping(Tc, th, w) == pytest.approx(N.imag / w, rel=1e-4)
    assert abs(N.real) < 1e-3 * abs(N.imag)


def test_series_and_load_path_law():
    assert describing.series(2.0, 2.0) == pytest.approx(1.0)
    nl = Nonlinear(deadband=Deadband(1e-4), load_spring=LoadSpring(1e13))
    assert load_path_force(1e8, 0.5e-4, nl) == 0.0
    assert load_path_force(1e8, -3e-4, nl) == pytest.approx(-(1e8 * 2e-4 + 1e13 * 8e-12))


# -- friction-only oscillator: linear decay 4 F_c / k per cycle ----------------------------------

def test_coulomb_oscillator_decays_linearly_by_4Fc_over_k():
    import exudyn as exu
    import exudyn.itemInterface as eii

    m, k, Fc, x0 = 10.0, 4.0e4, 20.0, 0.01           # 4 Fc / k = 2 mm per cycle, 5 cycles to stick
    ws = 1e-4                                        # velocity scale << peak velocity (0.63 m/s)
    SC = exu.SystemContainer()
    mbs = SC.AddSystem()
    n = mbs.AddNode(eii.Node1D(referenceCoordinates=[0.0], initialCoordinates=[x0]))
    mbs.AddObject(eii.Mass1D(nodeNumber=n, mass=m))
    ng = mbs.AddNode(eii.NodePointGround(referenceCoordinates=[0, 0, 0]))
    mgc = mbs.AddMarker(eii.MarkerNodeCoordinate(nodeNumber=ng, coordinate=0))
    mc = [mbs.AddMarker(eii.MarkerNodeCoordinate(nodeNumber=n, coordinate=0))]

    def uf(mbs_, t, itemNumber, u, v, stiffness, damping, offset):
        return stiffness * u - friction_torque(v, Fc, ws, 0.0)   # spring-like sign (Exudyn convention)

    mbs.AddObject(eii.CoordinateSpringDamper(markerNumbers=[mgc, mc[0]], stiffness=k, springForceUserFunction=uf))
    s = mbs.AddSensor(eii.SensorNode(nodeNumber=n, outputVariableType=exu.OutputVariableType.Coordinates,
                                     storeInternal=True, writeToFile=False))
    mbs.Assemble()
    T = 2 * math.pi * math.sqrt(m / k)
    ss = exu.SimulationSettings()
    ss.timeIntegration.endTime = 4.5 * T
    ss.timeIntegration.numberOfSteps = 9000
    ss.timeIntegration.verboseMode = 0
    ss.solution.file.write = False
    ss.timeIntegration.newton.useModifiedNewton = False
    mbs.SolveDynamic(ss, solverType=exu.DynamicSolverType.TrapezoidalIndex2)
    d = mbs.GetSensorStoredData(s)
    t, x = d[:, 0], d[:, 1]
    peaks = [x[(t > (j - 0.25) * T) & (t < (j + 0.25) * T)].max() for j in range(1, 5)]
    drops = -np.diff([x0] + peaks)
    assert drops == pytest.approx(4 * Fc / k, rel=0.02)


@pytest.fixture(scope="module")
def coarse():
    hw = load_config("single-engine")
    return hw, build_structure(hw, maxh=0.3)


# -- hardware description -----------------------------------------------------------------------

def _hw_dict(extra):
    import tomllib
    from pathlib import Path

    import fem_models.configs as cfg
    data = tomllib.loads((Path(cfg.__file__).parent / "single-engine.toml").read_text())
    data["nonlinear"] = extra
    return data


def test_nonlinear_table_parsed_and_off_by_default(coarse):
    hw = hardware_from_dict(_hw_dict({"friction": {"coulomb_torque": 1e3, "velocity_scale": 1e-3},
                                      "bearing": {"stiffness": 5e7, "block_mass": 50.0, "block_inertia": 5.0}}))
    assert hw.nonlinear.friction == GimbalFriction(1e3, 1e-3, 0.0)
    assert hw.nonlinear.bearing.damping == 0.0 and hw.nonlinear.deadband is None
    assert coarse[0].nonlinear.off


def test_friction_behind_the_bearing_is_flagged_by_its_closed_form_ratio():
    """c_eq w / K_b = 4 T_c / (pi theta K_b) for Coulomb friction (fast rates against w_s): flagged
    above tolerances.V12_BEARING_FRICTION_RATIO, and never without the bearing."""
    from verification import tolerances as tol
    from verification.suite.nonlinear import outside_range

    T_c, K_b, w = 1e3, 5e7, 2 * math.pi * 8.0
    fr = {"coulomb_torque": T_c, "velocity_scale": 1e-9}
    hw = hardware_from_dict(_hw_dict({"friction": fr, "bearing": {"stiffness": K_b, "block_mass": 20.0,
                                                                  "block_inertia": 1.0}}))
    a = hw.actuators[0]
    theta_edge = 4 * T_c / (math.pi * K_b * tol.V12_BEARING_FRICTION_RATIO)
    assert any("gimbal block" in s for s in outside_range(hw, a, 0.9 * theta_edge, 0.0, w))
    assert not any("gimbal block" in s for s in outside_range(hw, a, 1.1 * theta_edge, 0.0, w))
    hw_f = hardware_from_dict(_hw_dict({"friction": fr}))
    assert not any("gimbal block" in s for s in outside_range(hw_f, hw_f.actuators[0], 0.9 * theta_edge, 0.0, w))


@pytest.mark.parametrize("table, field", [
    ({"friction": {"coulomb_torque": "1e3", "velocity_scale": 1e-3}}, "hardware.nonlinear.friction.coulomb_torque"),
    ({"friction": {"coulomb_torque": 1e3}}, "hardware.nonlinear.friction"),
    ({"deadband": {"half_width": -1e-4}}, "hardware.nonlinear.deadband.half_width"),
    ({"bearing": {"stiffness": 5e7, "block_mass": 0.0, "block_inertia": 1.0}}, "hardware.nonlinear.bearing.block_mass"),
    ({"load_spring": {"cubic": True}}, "hardware.nonlinear.load_spring.cubic"),
    ({"backlash": {}}, "hardware.nonlinear"),
])
def test_bad_nonlinear_input_names_the_field(table, field):
    with pytest.raises(ValidationError) as e:
        hardware_from_dict(_hw_dict(table))
    assert e.value.field == field


# -- Exudyn: bearing in series, zero friction changes nothing -------------------------------------

def _linear(hw, mesh, n_modes=8):
    from multibody.exudyn_model import build_exudyn_model
    from verification.formulations import linearise
    return linearise(build_exudyn_model(mesh, hw, n_modes=n_modes))


def test_zero_level_friction_leaves_the_linearisation_unchanged(coarse):
    hw, mesh = coarse
    off = _linear(hw, mesh)
    zero = _linear(dataclasses.replace(hw, nonlinear=Nonlinear(friction=GimbalFriction(0.0, 1e-3, 0.0))), mesh)
    for a, b in zip((off.ss.A, off.ss.B, off.ss.C), (zero.ss.A, zero.ss.B, zero.ss.C)):
        np.testing.assert_allclose(b, a, rtol=0, atol=1e-9 * np.abs(a).max())


def test_bearing_in_series_moves_the_notch_by_the_series_law(coarse):
    from multibody.linearize import static_load_compliance
    from verification.identify import linear_notch_hz

    hw, mesh = coarse
    # the series law of the bearing and the structure alone: the shipped gimbal spring K_n
    # bypasses the bearing block (multibody.gimbal: structure to engine), a parallel path the law has not
    hw = dataclasses.replace(hw, engines=tuple(dataclasses.replace(e, K_n=np.zeros((3, 3)), D_n=np.zeros((3, 3)))
                                               for e in hw.engines))
    a = hw.actuators[0]
    off = _linear(hw, mesh)
    f_off = linear_notch_hz(off.ss, a.name, (2.0, 30.0))
    r = float(np.linalg.norm(gimbal_torque_arm(hw.engine(a.engine), a)))
    from multibody.exudyn_model import build_exudyn_model
    K_L = 1.0 / static_load_compliance(build_exudyn_model(mesh, hw, n_modes=8), off.parts)["C"][0, 0]
    K_rot = K_L * r ** 2
    K_b = 0.5 * K_rot                                # the notch frequency drops to sqrt(1/3)
    bear = Nonlinear(bearing=BearingElasticity(K_b, block_mass=20.0, block_inertia=1.0))
    f_b = linear_notch_hz(_linear(dataclasses.replace(hw, nonlinear=bear), mesh).ss, a.name, (2.0, 30.0))
    assert f_b / f_off == pytest.approx(math.sqrt(K_b / (K_b + K_rot)), rel=0.02)


# -- identification: H1 + notch fit on a system with a known zero pair ----------------------------

def test_h1_notch_identifies_a_known_zero_pair_from_repeated_sweeps():
    from scipy import signal

    from multibody.commands import chirp
    from verification.identify import h1, notch

    fz, zz, fp, zp = 9.3, 0.02, 3.0, 0.3                 # zero pair 9.3 Hz / 2 %, poles 3 Hz / 30 %
    wz, wp = 2 * np.pi * fz, 2 * np.pi * fp
    sys = signal.lti([1 / wz ** 2, 2 * zz / wz, 1.0], [1 / wp ** 2, 2 * zp / wp, 1.0])
    h, T, reps = 1e-3, 1.0, 4
    t = np.arange(int(reps * T / h)) * h
    sweeps = [chirp(1.0, 2.0, 30.0, T, t0=k * T) for k in range(reps)]
    u = np.array([sweeps[min(int(ti // T), reps - 1)](ti) for ti in t])
    _, y, _ = signal.lsim(sys, u, t)
    rng = np.random.default_rng(0)
    y = y + 1e-3 * np.std(y) * rng.standard_normal(y.size)
    n = int(T / h)
    est = h1(u[n:], y[n:], 1 / h, n, window="boxcar", noverlap=0)
    nt = notch(est, (3.0, 25.0), 0.5)
    assert nt.freq_hz == pytest.approx(fz, rel=3e-3)
    assert nt.zeta == pytest.approx(zz, abs=0.01)


def test_preloaded_deadband_is_not_crossed_and_unbiased_matches_closed_form(coarse):
    from verification.describing_model import equivalent_stiffness

    hw = dataclasses.replace(coarse[0], nonlinear=Nonlinear(deadband=Deadband(1e-4)))
    a = hw.actuators[0]
    K = a.params.K_ac
    assert equivalent_stiffness(hw, a, 2e-4, bias=5e-4) == pytest.approx(K, rel=1e-9)   # |bias| > b + d
    assert equivalent_stiffness(hw, a, 2e-4) == pytest.approx(describing.deadband_gain(2e-4, 1e-4, K))
    # a bias only partly closing the gap: between the two
    assert describing.deadband_gain(2e-4, 1e-4, K) < equivalent_stiffness(hw, a, 2e-4, bias=1.5e-4) < K


# -- stepped-sine dwells: the steady-state first harmonic (what V12 compares) ---------------------

def test_first_harmonic_is_exact_on_whole_periods_with_a_trend():
    from verification.identify import first_harmonic

    f, h = 7.3, 1e-3
    t = np.arange(0, 4 / f, h)
    Y = 0.7 * np.exp(-0.4j)
    y = 0.2 + 0.05 * t + np.real(Y * np.exp(2j * np.pi * f * t))
    got, rms = first_harmonic(t, y, f)
    assert got == pytest.approx(Y, abs=1e-12) and rms < 1e-12


def test_notch_from_dwell_points_recovers_a_known_zero_pair():
    from verification.identify import notch_from_points

    fz, zz, fp, zp = 9.3, 0.03, 3.0, 0.3                  # zero pair 9.3 Hz / 3 %, poles 3 Hz / 30 %
    f = 9.0 * np.linspace(0.8, 1.2, 9)                    # dwell grid not centred on the zero

    def H(f):
        s = 2j * np.pi * f
        return (s ** 2 / (2 * np.pi * fz) ** 2 + 2 * zz * s / (2 * np.pi * fz) + 1) / \
            (s ** 2 / (2 * np.pi * fp) ** 2 + 2 * zp * s / (2 * np.pi * fp) + 1)

    rng = np.random.default_rng(1)
    n = notch_from_points(f, H(f) * (1 + 0.002 * rng.standard_normal(f.size)))
    assert n.freq_hz == pytest.approx(fz, rel=2e-3)       # 1/25 of the 5 % point spacing
    assert n.zeta == pytest.approx(zz, abs=0.005)
    with pytest.raises(ValidationError):                   # the notch outside the dwells: said, not guessed
        notch_from_points(f * 1.5, H(f * 1.5))


@pytest.mark.slow
def test_a_crossed_deadband_leaves_the_load_admittance_notch_at_the_linear_one(coarse):
    """First-harmonic identity: the structure and engine are linear, so the first harmonic of the
    stroke is ``X_a1 = Y(w) F_1`` whatever the actuator's force law, and the zero of ``x_a / f`` is
    the linear load's even with the rod-end gap crossed every cycle (what explains why MASV's
    describing function cannot move the ``x_a`` notch through ``K_ac``)."""
    from multibody.exudyn_model import build_exudyn_model
    from verification.identify import dwell_test, linear_notch_hz, notch_from_points

    hw, mesh = coarse
    a = hw.actuators[0]
    f_lin = linear_notch_hz(_linear(hw, mesh).ss, a.name, (2.0, 30.0))
    b = 5e-5
    hw_d = dataclasses.replace(hw, nonlinear=Nonlinear(deadband=Deadband(b)))
    f = f_lin * np.linspace(0.85, 1.15, 7)
    dw, sim = dwell_test(build_exudyn_model(mesh, hw_d, n_modes=8), a.name, a.engine, 5e-5, f, 1 / (100 * f[-1]),
                         settle_cycles=6, measure_cycles=4)
    bias = abs(sim.x_i[a.name][0] - sim.x_a[a.name][0])
    assert np.all(dw.deflection > bias + b)                # the gap is crossed at every dwell
    assert dw.distortion.max() > 0.3                       # and the stroke is far from sinusoidal
    assert notch_from_points(dw.freq_hz, dw.H_load).freq_hz == pytest.approx(f_lin, rel=2e-3)


@pytest.mark.slow
def test_dwells_on_the_linear_exudyn_model_find_the_linearisation_notch(coarse):
    from multibody.exudyn_model import build_exudyn_model
    from verification.identify import dwell_test, linear_notch_hz, notch_from_points

    hw, mesh = coarse
    a = hw.actuators[0]
    f_lin = linear_notch_hz(_linear(hw, mesh).ss, a.name, (2.0, 30.0))
    f = f_lin * np.linspace(0.85, 1.15, 7)
    dw, _ = dwell_test(build_exudyn_model(mesh, hw, n_modes=8), a.name, a.engine, 2e-4, f, 1 / (100 * f[-1]),
                       settle_cycles=6, measure_cycles=4)
    assert notch_from_points(dw.freq_hz, dw.H).freq_hz == pytest.approx(f_lin, rel=2e-3)
    away = np.abs(f - f_lin) > 0.04 * f_lin               # away from the notch the transient is gone
    assert dw.drift[away].max() < 0.01


def test_gimbal_damping_enters_masv_where_exudyn_has_it(coarse):
    """The describing function of friction is a gimbal damper: the same damper c in the Exudyn
    model (a linear friction law) and in MASV (D_n += c) move the notch alike.

    With every FE mode dynamic in MASV (cutoff above all of them).  At the case's 100 Hz cutoff
    MASV's shift is 0.72 of Exudyn's at every c from 2e4 to 2e5 N m s/rad: the quasi-static
    residual flexibility carries no gimbal damping; for the
    dampers V12 meets (c < 1e5) that is below 0.3 % of the notch."""
    from masv.analysis import piston_antiresonance_hz
    from verification.describing_model import equivalent_model
    from verification.identify import linear_notch_hz

    hw, mesh = coarse
    a = hw.actuators[0]
    c = 1.0e5                                         # N m s/rad
    visc = dataclasses.replace(hw, nonlinear=Nonlinear(friction=GimbalFriction(0.0, 1e-3, c)))
    f_ex0 = linear_notch_hz(_linear(hw, mesh, 16).ss, a.name, (2.0, 30.0))
    f_ex = linear_notch_hz(_linear(visc, mesh, 16).ss, a.name, (2.0, 30.0))
    modal, settings = _masv_inputs(hw, mesh)
    f_m0 = piston_antiresonance_hz(equivalent_model(modal, hw, settings, 1.0, 1.0, 1.0), a.name, (2.0, 30.0))
    f_m = piston_antiresonance_hz(equivalent_model(modal, visc, settings, 1.0, 1.0, 1.0), a.name, (2.0, 30.0))
    assert f_m0 == pytest.approx(f_ex0, rel=2e-4)      # all modes dynamic: the same linear notch
    assert f_ex / f_ex0 - 1 > 0.005                   # the damper does move the notch
    assert f_m / f_m0 - 1 == pytest.approx(f_ex / f_ex0 - 1, rel=0.1)


def _masv_inputs(hw, mesh):
    from fem_models.modes import compute_modal_data
    from fem_models.system import assemble_system
    from verification.cases import Analysis

    modal = compute_modal_data(assemble_system(mesh, hw), hw, n_modes=2 * len(hw.engines) + 60, zeta=0.0,
                               residual=True)
    return modal, Analysis(fem_modes=60, cutoff_hz=5000.0)


def test_linear_checks_use_the_options_off_model_exactly(coarse):
    """A case with nonlinear options: V6-V9's Exudyn model is the options-off one (the same
    linearisation to the last digit); the options reach only V12's own model."""
    from verification.cases import Analysis
    from verification.formulations import build_exudyn, linearise

    hw, mesh = coarse
    st = Analysis(cb_modes=8)
    nl = Nonlinear(friction=GimbalFriction(1e3, 1e-3), deadband=Deadband(5e-5),
                   bearing=BearingElasticity(5e7, 20.0, 1.0))
    off = linearise(build_exudyn(mesh, hw, st), False)
    on = linearise(build_exudyn(mesh, dataclasses.replace(hw, nonlinear=nl), st), False)
    for a, b in zip((off.ss.A, off.ss.B, off.ss.C, off.ss.D), (on.ss.A, on.ss.B, on.ss.C, on.ss.D)):
        np.testing.assert_array_equal(b, a)


# -- the gimbal block node in MASV's describing model (friction before the bearing) -----------------

def test_maxwell_element_closed_form_and_limits():
    """A damper c in series with the bearing K_b: K_eq = K_b (w c)^2 / (K_b^2 + (w c)^2),
    c_eq = c K_b^2 / (K_b^2 + (w c)^2); c -> 0 gives nothing, K_b -> inf the damper alone, c -> inf
    the spring alone."""
    c, K_b, w = 1.0e5, 5.0e7, 2 * math.pi * 8.0
    Z = describing.maxwell(c, K_b, w)
    den = K_b ** 2 + (w * c) ** 2
    assert Z.real == pytest.approx(K_b * (w * c) ** 2 / den, rel=1e-12)
    assert Z.imag / w == pytest.approx(c * K_b ** 2 / den, rel=1e-12)
    assert describing.maxwell(0.0, K_b, w) == 0
    assert describing.maxwell(c, 1e18, w).imag / w == pytest.approx(c, rel=1e-9)
    assert describing.maxwell(1e16, K_b, w).real == pytest.approx(K_b, rel=1e-6)
    beta = 1.6e-4                                      # the bearing's own loss (SPEC 4.4) in series
    Zb = K_b * (1 + 1j * w * beta)
    assert describing.maxwell(c, K_b, w, beta) == pytest.approx(Zb * 1j * w * c / (Zb + 1j * w * c), rel=1e-12)


@pytest.fixture(scope="module")
def block_inputs(coarse):
    """Single engine (coarse), damped with C = beta K at the 100 Hz cutoff: the block's mode
    (1125 Hz) is a Kelvin-Voigt static mode."""
    from verification.cases import Analysis
    from verification.formulations import damped, static_damping_of

    hw, mesh = coarse
    modal0, _ = _masv_inputs(hw, mesh)
    st = Analysis(fem_modes=60, cutoff_hz=100.0)
    _, modal = damped(modal0, hw, st)
    beta = static_damping_of(modal, st)
    assert beta is not None
    return hw, modal, st, beta


def _with_elements(hw, bearing=None, friction=None, K_ac=None):
    acts = hw.actuators if K_ac is None else tuple(
        dataclasses.replace(a, params=dataclasses.replace(a.params, K_ac=K_ac)) for a in hw.actuators)
    return dataclasses.replace(hw, actuators=acts, nonlinear=Nonlinear(bearing=bearing, friction=friction))


@pytest.mark.parametrize("J_b, cutoff, D_b, rel", [(1.0, 100.0, 0.0, 1e-9), (1.0, 100.0, 3e4, 1e-9),
                                                   (1e-4, 5000.0, 0.0, 1e-6)])
def test_block_node_engine_sees_the_maxwell_element(coarse, block_inputs, J_b, cutoff, D_b, rel):
    """With the actuators unloaded (K_ac -> 0) the chain structure - friction c - block - bearing -
    engine is a Maxwell element across the gimbal: the engine's response beta_pitch / tau_pitch with
    the block node equals that of the plain model with K_n += Re Z, D_n += Im Z / w
    (masv.describing.maxwell), at any w.  The block as a static Kelvin-Voigt mode (cutoff 100 Hz,
    exact; with and without the bearing's own damper D_b) and as a dynamic mode of inertia J_b
    (every mode dynamic: J_b w^2 / K_b of difference)."""
    from masv import signals
    from masv.frequency import frequency_response
    from verification.cases import Analysis
    from verification.describing_model import with_block
    from verification.formulations import build_masv_model, damped, static_damping_of

    hw, mesh = coarse
    modal0, _ = _masv_inputs(hw, mesh)
    st = Analysis(fem_modes=60, cutoff_hz=cutoff)
    _, modal = damped(modal0, hw, st)
    beta = static_damping_of(modal, st)
    c, K_b = 1.0e5, 5.0e7
    hwb = _with_elements(hw, BearingElasticity(K_b, damping=D_b, block_mass=20.0, block_inertia=J_b), K_ac=1e-3)
    e = modal.engines[0]
    ax = np.asarray(e.axes)
    with_node = build_masv_model(with_block(modal, hwb, c, beta), hwb, st, condensation="loaded")
    for f_hz in (3.0, 8.0, 20.0):
        w = 2 * math.pi * f_hz
        Z = describing.maxwell(c, K_b, w, beta, D_b)
        plain = dataclasses.replace(modal, engines=(dataclasses.replace(
            e, K_n=e.K_n + Z.real * ax @ ax.T, D_n=e.D_n + Z.imag / w * ax @ ax.T),))
        m_plain = build_masv_model(plain, _with_elements(hw, K_ac=1e-3), st, condensation="loaded")
        resp = [frequency_response(m, [f_hz], [signals.torque(e.name, k) for k in "xyz"],
                                   [signals.beta(e.name, "pitch")])[0, 0] @ ax[:, 0] for m in (with_node, m_plain)]
        assert abs(resp[0] / resp[1] - 1) < rel


def test_block_node_limits_are_the_bearing_only_and_the_no_bearing_models(block_inputs):
    """c -> 0: the block node is the bearing as a residual stroke flexibility A^T A / K_b (1/K =
    1/K_L + 1/K_b in the notch, quasi-static block); K_b -> inf: the block is the engine, friction a
    gimbal damper on it (the model without a bearing)."""
    from masv import signals
    from masv.frequency import frequency_response
    from verification.describing_model import with_bearing, with_block
    from verification.formulations import build_masv_model

    hw, modal, st, beta = block_inputs
    a = hw.actuators[0]
    c, K_b = 1.0e5, 5.0e7
    f = np.array([4.0, 7.6, 9.9, 15.0])

    def H(m):
        return frequency_response(m, f, [signals.command(a.name)], [signals.actuator_signal("x_a", a.name)])[:, 0, 0]

    hb = _with_elements(hw, BearingElasticity(K_b, block_mass=20.0, block_inertia=1.0))
    node0 = build_masv_model(with_block(modal, hb, 0.0, beta), hb, st, condensation="loaded")
    series = build_masv_model(with_bearing(modal, hb, K_b), hb, st, condensation="loaded")
    np.testing.assert_allclose(H(node0), H(series), rtol=1e-9)
    stiff = _with_elements(hw, BearingElasticity(1e16, block_mass=20.0, block_inertia=1.0))
    node_inf = build_masv_model(with_block(modal, stiff, c, beta), stiff, st, condensation="loaded")
    e = modal.engines[0]
    ax = np.asarray(e.axes)
    on_engine = dataclasses.replace(modal, engines=(dataclasses.replace(e, D_n=e.D_n + c * ax @ ax.T),))
    np.testing.assert_allclose(H(node_inf), H(build_masv_model(on_engine, hw, st, condensation="loaded")), rtol=1e-6)


def test_block_node_balances_the_block_torque(block_inputs):
    """At any w the block's torque balance holds on MASV's outputs: A F = Z_b delta + i w c theta_b
    (massless block; delta = theta_b - theta_e from the <engine>-block and engine rotations), and
    the rotations' residual share (S_res) off: MASV's residual carries no gimbal damping,
    so with it the balance holds to the residual's share of theta_b (2e-6 here)."""
    from masv import signals
    from masv.frequency import frequency_response
    from verification.describing_model import with_block
    from verification.formulations import build_masv_model

    hw, modal, st, beta = block_inputs
    st = dataclasses.replace(st, residual=False)
    c, K_b = 1.0e5, 5.0e7
    hb = _with_elements(hw, BearingElasticity(K_b, block_mass=20.0, block_inertia=1.0))
    m = build_masv_model(with_block(modal, hb, c, beta), hb, st, condensation="loaded")
    e = hw.engines[0]
    outs = ([signals.actuator_signal("f", a.name) for a in hw.actuators]
            + [signals.beta(n, k) for n in (e.name, f"{e.name}-block") for k in ("pitch", "yaw")])
    A = np.column_stack([gimbal_torque_arm(e, a) for a in hw.actuators])
    for f_hz in (5.0, 9.0):
        w = 2 * math.pi * f_hz
        y = frequency_response(m, [f_hz], [signals.command(hw.actuators[0].name)], outs)[0, :, 0]
        F, th_e, th_b = y[:2], y[2:4], y[4:6]
        delta = th_b - th_e
        lhs = A @ F
        rhs = K_b * (1 + 1j * w * beta) * delta + 1j * w * c * th_b
        assert np.abs(lhs - rhs).max() < 1e-8 * np.abs(lhs).max()


def test_block_node_lifts_the_friction_behind_the_bearing_limit():
    from verification.suite.nonlinear import outside_range

    hw = hardware_from_dict(_hw_dict({"friction": {"coulomb_torque": 1e3, "velocity_scale": 1e-9},
                                      "bearing": {"stiffness": 5e7, "block_mass": 20.0, "block_inertia": 1.0}}))
    a, w = hw.actuators[0], 2 * math.pi * 8.0
    assert any("gimbal block" in s for s in outside_range(hw, a, 1e-5, 0.0, w))
    assert not any("gimbal block" in s for s in outside_range(hw, a, 1e-5, 0.0, w, block_node=True))


def test_a_gimbal_damper_on_the_block_enters_masv_where_exudyn_has_it(coarse):
    """Friction's equivalent damper behind the bearing: a linear damper c on Exudyn's gimbal block
    (a viscous friction law) with K_b = 5e7 N m/rad, linearised, against MASV with the block node
    (every mode dynamic); the old placement (damper on the engine, bearing in R_res) is further off.
    Measured: bearing alone 7.6499 / 7.6501 Hz (Exudyn / MASV); with c = 1e5 N m s/rad on the block
    +0.0342 Hz in Exudyn, +0.0330 Hz with the block node, +0.154 Hz with the damper on the engine."""
    from masv.analysis import piston_antiresonance_hz
    from verification.describing_model import equivalent_model, with_bearing
    from verification.formulations import build_masv_model
    from verification.identify import linear_notch_hz

    hw, mesh = coarse
    a = hw.actuators[0]
    c, K_b = 1.0e5, 5.0e7
    bear = BearingElasticity(K_b, block_mass=20.0, block_inertia=1.0)
    both = _with_elements(hw, bear, GimbalFriction(0.0, 1e-3, c))
    f_ex_b = linear_notch_hz(_linear(_with_elements(hw, bear), mesh, 16).ss, a.name, (2.0, 30.0))
    f_ex = linear_notch_hz(_linear(both, mesh, 16).ss, a.name, (2.0, 30.0))
    modal, settings = _masv_inputs(hw, mesh)
    band = (2.0, 30.0)
    f_m_b = piston_antiresonance_hz(equivalent_model(modal, _with_elements(hw, bear), settings, 1.0, 1.0, 1.0), a.name, band)
    f_m = piston_antiresonance_hz(equivalent_model(modal, both, settings, 1.0, 1.0, 1.0), a.name, band)
    e = modal.engines[0]
    ax = np.asarray(e.axes)
    old = dataclasses.replace(with_bearing(modal, both, K_b), engines=(dataclasses.replace(e, D_n=e.D_n + c * ax @ ax.T),))
    f_old = piston_antiresonance_hz(build_masv_model(old, both, settings), a.name, band)
    assert f_m_b == pytest.approx(f_ex_b, rel=2e-3)
    assert abs(f_m / f_m_b - f_ex / f_ex_b) < 0.1 * abs(f_ex / f_ex_b - 1) + 2e-4
    assert abs(f_old / f_m_b - f_ex / f_ex_b) > 2 * abs(f_m / f_m_b - f_ex / f_ex_b)


def test_without_kelvin_voigt_static_modes_the_old_placement_is_kept_and_flagged(block_inputs):
    """An undamped-static model (quasi-static static modes) cannot put a damper on the block's
    static mode: block_node_holds is False, and equivalent_model is the bearing in R_res with
    friction's damper on the engine (the limit V12_BEARING_FRICTION_RATIO flags)."""
    from masv import signals
    from masv.frequency import frequency_response
    from verification.describing_model import block_node_holds, equivalent_damping, equivalent_model, with_bearing
    from verification.formulations import build_masv_model

    hw, modal, st, _ = block_inputs
    quasi = dataclasses.replace(st, damped_static_modes=False)
    both = _with_elements(hw, BearingElasticity(5e7, block_mass=20.0, block_inertia=1.0),
                          GimbalFriction(1e3, 4e-3, 0.0))
    assert block_node_holds(modal, both, st) and not block_node_holds(modal, both, quasi)
    theta, w = 1e-4, 2 * math.pi * 7.6
    c = equivalent_damping(both, theta, w)
    e = modal.engines[0]
    ax = np.asarray(e.axes)
    old = dataclasses.replace(with_bearing(modal, both, 5e7), engines=(dataclasses.replace(e, D_n=e.D_n + c * ax @ ax.T),))
    a = hw.actuators[0].name
    io = ([signals.command(a)], [signals.actuator_signal("x_a", a)])
    H = frequency_response(equivalent_model(modal, both, quasi, theta, 1.0, w), [7.6], *io)[0, 0, 0]
    H_old = frequency_response(build_masv_model(old, both, quasi), [7.6], *io)[0, 0, 0]
    assert H == pytest.approx(H_old, rel=1e-12)
