"""Physics checks of the Exudyn TVC model (multibody.exudyn_model / linearize / simulate).

Reference values are closed forms (paper Eqs. 9, 10, 15-23; SPEC 4.2 gravity stiffness), the
hardware geometry (V5) and agreement between the nonlinear simulation and the linearisation (V9).
"""
from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from fem_models.configs import load_config
from fem_models.hardware import engine_mass_properties
from fem_models.structures import build_structure
from masv import signals as sig
from masv.validation import ValidationError
from multibody.exudyn_model import build_exudyn_model, marker_points
from multibody.hydraulics import actuator_jacobians, actuator_rhs, equilibrium_state
from multibody.linearize import (exudyn_ode2_eigenfrequencies_hz, linearize, linearized_parts,
                                 spring_eigenfrequencies_hz, state_matrices, static_load_compliance)
from multibody.simulate import simulate

N_MODES = 12


def _variant(hw, E_factor=1.0, K_ac=None, thrust=None):
    s = hw.structure
    mat = dataclasses.replace(s.material, E=s.material.E * E_factor)
    hw = dataclasses.replace(hw, structure=dataclasses.replace(s, material=mat))
    if K_ac is not None:
        hw = dataclasses.replace(hw, actuators=tuple(dataclasses.replace(a, params=a.params.replace(K_ac=K_ac))
                                                     for a in hw.actuators))
    if thrust is not None:
        hw = dataclasses.replace(hw, engines=tuple(dataclasses.replace(e, thrust=thrust) for e in hw.engines))
    return hw


def _build(hw, **kw):
    return build_exudyn_model(build_structure(hw), hw, n_modes=kw.pop("n_modes", N_MODES), **kw)


@pytest.fixture(scope="module")
def hw():
    return load_config("single-engine")


@pytest.fixture(scope="module")
def model(hw):
    return _build(hw)


@pytest.fixture(scope="module")
def parts(model):
    return linearized_parts(model)


def _geometry(hw):
    """Per actuator: moment arm R about its gimbal axis, J about that axis, m g h + K_n and D_n (from hardware)."""
    e = hw.engines[0]
    mp = engine_mass_properties(e)
    g = np.linalg.norm(hw.gravity)
    out = {}
    for a in hw.actuators:
        r = a.engine_point - e.gimbal
        arm = np.cross(r, a.line_of_action)
        axis = e.pitch_axis if abs(arm @ e.pitch_axis) > abs(arm @ e.yaw_axis) else e.yaw_axis
        J = axis @ mp.inertia_about(np.zeros(3)) @ axis
        h = (mp.cg @ hw.gravity) / g             # COM below the gimbal along gravity
        # gravity pendulum stiffness m g h plus the gimbal spring K_n about that axis (SPEC 4.1; the
        # shipped hardware carries one), and the gimbal damper D_n
        out[a.name] = dict(R=abs(arm @ axis), J=J, Kn=mp.mass * g * h + axis @ e.K_n @ axis,
                           Dn=axis @ e.D_n @ axis, axis=axis)
    return out


# -- hydraulics ---------------------------------------------------------------------------

def test_hydraulic_jacobians_are_the_rhs_coefficients(hw):
    p = hw.actuators[0].params
    A, bx, bu = actuator_jacobians(p)
    s0 = np.array([1e-3, 2.0, 1e-4, 1e-2])
    f0 = actuator_rhs(p, s0, 2e-4, 1e-3)
    assert np.allclose(f0, A @ s0 + bx * 2e-4 + bu * 1e-3, rtol=1e-12, atol=1e-9 * np.abs(f0).max())
    s = equilibrium_state(p, f=5e3, x_a=1e-3)
    assert np.allclose(actuator_rhs(p, s, 1e-3, p.k_fb * 1e-3 / p.k_tm), 0.0, atol=1e-9)


def test_linearised_actuator_blocks_match_physical_equations(model, parts):
    """The ODE1 Jacobian from Exudyn residuals equals the hydraulic equations (exact, linear)."""
    m = len(model.actuators)
    for j, a in enumerate(model.actuators):
        A, bx, bu = actuator_jacobians(model.actuators[a].params)
        idx = [q * m + j for q in range(4)]
        assert np.allclose(parts.G_y[np.ix_(idx, idx)], A, rtol=1e-6, atol=1e-9 * np.abs(A).max())
        assert np.allclose(parts.G_u[idx, j], bu, rtol=1e-9)
        xa_row = parts.C_z[parts.output_names.index(sig.actuator_signal("x_a", a))]
        assert np.allclose(parts.G_z[idx], np.outer(bx, xa_row), rtol=1e-5, atol=1e-6 * np.abs(bx).max() * np.abs(xa_row).max())


# -- V5 geometry --------------------------------------------------------------------------

def test_marker_points_equal_hardware(model, hw):
    mp = marker_points(model)
    for a in hw.actuators:
        got = mp["actuators"][a.name]
        assert np.abs(got["a"] - a.structure_point).max() < 1e-9
        assert np.abs(got["b"] - a.engine_point).max() < 1e-9
        assert np.abs(got["p"] - a.line_of_action).max() < 1e-9
    for e in hw.engines:
        assert np.abs(mp["engines"][e.name]["G"] - e.gimbal).max() < 1e-9


def test_model_from_a_saved_mesh_file_is_the_same_model(model, hw, tmp_path):
    """The exported FE mesh (fem_models' masv-femesh file) builds the same reduced model: same
    spring-mode eigenfrequencies as the model built from the mesh in memory."""
    from fem_models.mesh import save_mesh
    path = save_mesh(build_structure(hw), tmp_path / "structure.npz")
    from_file = build_exudyn_model(str(path), hw, n_modes=N_MODES)
    np.testing.assert_allclose(spring_eigenfrequencies_hz(from_file)[:6], spring_eigenfrequencies_hz(model)[:6],
                               rtol=1e-9)
    (tmp_path / "bad.npz").write_bytes(b"not a mesh")
    with pytest.raises(ValidationError, match="bad.npz"):
        build_exudyn_model(tmp_path / "bad.npz", hw, n_modes=N_MODES)


# -- gravity and thrust on a hanging engine ----------------------------------------------------

def test_hanging_engine_gravity_stiffness_and_thrust(hw):
    """Soft actuators (K_ac = 1 N/m) on a stiff structure: the gimbal modes are the gravity
    pendulum with the gimbal spring, omega^2 = (m g h + K_n) / J (SPEC 4.2), which Exudyn's ODE2 eigenvalues miss (no lambda C_qq).
    A follower thrust through the gimbal adds no moment: same frequency; it pushes the gimbal up."""
    geo = _geometry(hw)
    soft = _variant(hw, E_factor=100.0, K_ac=1.0)
    m0 = _build(soft, n_modes=4)
    f = spring_eigenfrequencies_hz(m0, 2)
    expected = sorted(np.sqrt(g["Kn"] / g["J"]) / (2 * np.pi) for g in geo.values())
    assert np.allclose(f, expected, rtol=2e-3)
    # Exudyn's own ODE2 eigenvalues miss the gravity part m g h (no lambda C_qq): only the gimbal spring
    e0 = hw.engines[0]
    spring_only = min(np.sqrt((g["axis"] @ e0.K_n @ g["axis"]) / g["J"]) / (2 * np.pi) for g in geo.values())
    assert exudyn_ode2_eigenfrequencies_hz(m0, 1)[0] < spring_only * (1 + 2e-3) < 0.995 * expected[0]
    z0 = _gimbal_z(m0)
    T = 1.86e6
    m1 = _build(_variant(hw, E_factor=100.0, K_ac=1.0, thrust=T), n_modes=4)
    assert np.allclose(spring_eigenfrequencies_hz(m1, 2), expected, rtol=2e-3)
    lam = m1.metadata["equilibrium"]["lambda0"]
    assert _gimbal_z(m1) > z0 + 1e-9          # thrust lifts the gimbal against gravity
    assert np.abs(lam).max() > 0.9 * T        # the joint carries the thrust


def _gimbal_z(model):
    import exudyn as exu
    e = next(iter(model.engines.values()))
    return model.mbs.GetMarkerOutput(e.gimbal_marker, exu.OutputVariableType.Position)[2]


# -- simplex limits (Eqs. 9, 10) ----------------------------------------------------------

def test_pendulum_and_load_resonance_match_simplex_closed_forms(hw, model, parts):
    """Eq. 9 with K_L = 1/C from the inertia-relieved static compliance; Eq. 10 with K_ac -> inf."""
    geo = _geometry(hw)
    comp = static_load_compliance(model, parts=parts)
    KL = dict(zip(comp["actuators"], comp["K_L"]))
    Kac = hw.actuators[0].params.K_ac
    fp = sorted(np.sqrt(((1 / (1 / KL[a] + 1 / Kac)) * g["R"]**2 + g["Kn"]) / g["J"]) / (2 * np.pi)
                for a, g in geo.items())
    assert np.allclose(spring_eigenfrequencies_hz(model, 2, parts=parts), fp, rtol=0.02)
    rigid = _build(_variant(hw, K_ac=1e13))
    fL = sorted(np.sqrt((KL[a] * g["R"]**2 + g["Kn"]) / g["J"]) / (2 * np.pi) for a, g in geo.items())
    assert np.allclose(spring_eigenfrequencies_hz(rigid, 2), fL, rtol=0.03)


def _simplex_A(p, J, R, KL, Kn, Dn=0.0):
    """Paper Eq. 21, written out here independently of masv."""
    KT = 1 / (1 / KL + 1 / p.K_ac)
    kv = p.k_v * p.omega_v**2
    A = np.zeros((6, 6))
    A[0, 2] = 1 / p.A_p
    A[1, 0] = KT / p.A_p; A[1, 1] = -1 / p.tau_d; A[1, 4] = -KT * R / p.A_p
    A[2, 3] = 1.0
    A[3, 0] = -kv * KT * (p.k_d / p.A_p + p.k_fb / KL)
    A[3, 1] = kv * p.k_d / p.tau_d
    A[3, 2] = -p.omega_v**2
    A[3, 3] = -2 * p.zeta_v * p.omega_v
    A[3, 4] = kv * R * (p.k_d / p.A_p * KT - p.k_fb * (1 - KT / KL))
    A[4, 5] = 1.0
    A[5, 0] = KT * R / J; A[5, 4] = -(Kn + KT * R**2) / J; A[5, 5] = -Dn / J
    return A


def test_closed_loop_eigenvalues_approach_simplex_on_stiff_structure(hw):
    stiff = _variant(hw, E_factor=30.0)
    m = _build(stiff)
    parts = linearized_parts(m)
    A = state_matrices(parts)[0]
    ev = np.linalg.eigvals(A)
    comp = static_load_compliance(m, parts=parts)
    geo = _geometry(hw)
    p = hw.actuators[0].params
    for a, KL in zip(comp["actuators"], comp["K_L"]):
        g = geo[a]
        for lam in np.linalg.eigvals(_simplex_A(p, g["J"], g["R"], KL, g["Kn"], g["Dn"])):
            d = np.min(np.abs(ev - lam))
            assert d < 0.01 * abs(lam), (a, lam, d)


# -- V9: nonlinear vs linear ----------------------------------------------------------------

def test_small_step_nonlinear_matches_linearisation(model, hw, tmp_path, monkeypatch):
    import control
    monkeypatch.chdir(tmp_path)                            # Exudyn must not write solution files here
    sys_ = linearize(model)
    assert np.max(np.linalg.eigvals(sys_.A).real) < 0      # servo loops closed and stable
    a0 = hw.actuator_names[0]
    I = 1e-4
    r = simulate(model, {a0: lambda t: I}, t_end=0.25, h=5e-4)
    u = np.zeros((sys_.ninputs, len(r.time))); u[0] = I
    lin = control.forced_response(sys_, T=r.time, U=u)
    e = hw.engine_names[0]
    for name, arr in [(sig.actuator_signal("x_a", a0), r.x_a[a0]), (sig.actuator_signal("f", a0), r.f[a0]),
                      (sig.beta(e, "pitch") if abs(np.ptp(r.beta_pitch[e])) > abs(np.ptp(r.beta_yaw[e]))
                       else sig.beta(e, "yaw"),
                       r.beta_pitch[e] if abs(np.ptp(r.beta_pitch[e])) > abs(np.ptp(r.beta_yaw[e])) else r.beta_yaw[e])]:
        y = lin.outputs[sys_.output_labels.index(name)]
        d = arr - arr[0]
        assert np.sqrt(np.mean((d - y)**2)) < 0.02 * np.abs(y).max(), name
    assert list(tmp_path.iterdir()) == []


def test_solver_settings_reach_exudyn_and_unknown_ones_are_refused(model, hw, tmp_path, monkeypatch):
    """``solver_settings`` of ``simulate`` (the benchmark's solver comparison): the trapezoidal rule
    (rho_inf = 1) is a different integrator, so the history moves, but only by its discretisation
    error (the step agrees to 1 % of peak); the same settings twice give the same history; an unknown
    field is refused before any work."""
    from masv.validation import ValidationError

    monkeypatch.chdir(tmp_path)
    a0 = hw.actuator_names[0]
    cmd = {a0: lambda t: 1e-4}
    with pytest.raises(ValidationError, match="solver_settings"):
        simulate(model, cmd, t_end=0.01, h=5e-4, solver_settings={"timeIntegration.noSuchField": 1})
    ga = simulate(model, cmd, t_end=0.05, h=5e-4)
    tr = simulate(model, cmd, t_end=0.05, h=5e-4, solver_settings={"timeIntegration.generalizedAlpha.spectralRadius": 1.0})
    tr2 = simulate(model, cmd, t_end=0.05, h=5e-4, solver_settings={"timeIntegration.generalizedAlpha.spectralRadius": 1.0})
    x, y = ga.x_a[a0] - ga.x_a[a0][0], tr.x_a[a0] - tr.x_a[a0][0]
    assert not np.array_equal(x, y)
    assert np.abs(x - y).max() < 0.01 * np.abs(x).max()
    np.testing.assert_array_equal(tr.x_a[a0], tr2.x_a[a0])
    assert tr.metadata["solver_settings"] == {"timeIntegration.generalizedAlpha.spectralRadius": "1.0"}


# -- static modes ----------------------------------------------------------------------------

def test_rbe3_is_softer_than_rigid_fittings_and_clamp_is_dirichlet(hw, model, parts):
    m3 = _build(hw, static_modes="RBE3")
    assert m3.metadata["static_modes"] == "RBE3"
    B = m3.fem.modeBasis["matrix"]
    clamp = next(ns for ns in m3.fem.nodeSets if ns["Name"] == "clamp")["NodeNumbers"]
    dofs = (3 * np.asarray(clamp)[:, None] + np.arange(3)).ravel()
    assert np.abs(B[dofs]).max() == 0.0
    k2 = static_load_compliance(model, parts=parts)["K_L"]
    k3 = static_load_compliance(m3)["K_L"]
    assert np.all(k3 < k2) and np.all(k3 > 0.5 * k2)


# -- command signals: step, sine, chirp ------------------------------------------------------

def test_command_signals_start_at_t0_and_sweep_between_f0_and_f1():
    from multibody.commands import chirp, sine, step
    s = step(2.0, t0=0.1)
    assert s(0.0999) == 0.0 and s(0.1) == 2.0
    w = sine(1.0, 5.0, t0=0.2)
    assert w(0.1) == 0.0 and w(0.2) == 0.0 and w(0.25) == pytest.approx(1.0)     # quarter period
    laws = {"logarithmic": lambda tau: 2.0 * 10.0 ** (tau / 2.0), "linear": lambda tau: 2.0 + 9.0 * tau}
    for method, f_inst in laws.items():
        c = chirp(1.0, 2.0, 20.0, duration=2.0, t0=0.5, method=method)
        t = np.linspace(0.5, 2.5, 400001)
        y = np.array([c(x) for x in t])
        zc = t[1:][np.diff(np.signbit(y)) != 0]        # zero crossings, half a period apart
        mid, half = 0.5 * (zc[1:] + zc[:-1]) - 0.5, np.diff(zc)
        np.testing.assert_allclose(0.5 / half, f_inst(mid), rtol=0.01, err_msg=method)
        assert mid[0] < 0.4 and mid[-1] > 1.95          # the law holds over the whole sweep
        assert c(0.49) == 0.0 and c(2.51) == 0.0
    with pytest.raises(ValidationError, match="frequency_hz"):
        sine(1.0, 0.0)
    with pytest.raises(ValidationError, match="method"):
        chirp(1.0, 1.0, 2.0, 1.0, method="cubic")
    with pytest.raises(ValidationError, match="amplitude"):
        step(float("nan"))


def test_sine_steady_state_amplitude_is_the_linearised_gain(model, hw):
    """A small 4 Hz sine command: the nonlinear stroke follows the linearisation, and its amplitude
    over the last period is |H(j omega)| A (the closed-loop gain of the physical model)."""
    import control
    from multibody.commands import sine
    sys_ = linearize(model)
    a0 = hw.actuator_names[0]
    A, f = 2e-5, 4.0
    r = simulate(model, {a0: sine(A, f)}, t_end=2.0, h=5e-4)
    u = np.zeros((sys_.ninputs, len(r.time)))
    u[0] = [sine(A, f)(t) for t in r.time]
    name = sig.actuator_signal("x_a", a0)
    y = control.forced_response(sys_, T=r.time, U=u).outputs[sys_.output_labels.index(name)]
    d = r.x_a[a0] - r.x_a[a0][0]
    assert np.sqrt(np.mean((d - y) ** 2)) < 0.02 * np.abs(y).max()
    H = control.frequency_response(sys_[sys_.output_labels.index(name), sys_.input_labels.index(sig.command(a0))],
                                   [2 * np.pi * f])
    last = r.time >= r.time[-1] - 1.0 / f
    assert 0.5 * np.ptp(d[last]) == pytest.approx(abs(complex(np.asarray(H.complex).ravel()[0])) * A, rel=0.03)


def test_metadata_records_the_cb_modes_built(model, hw):
    md = model.metadata
    assert md["n_cb_modes"] == N_MODES == len(md["fixed_interface_frequencies_hz"])
    # RBE2: 6 static modes per interface patch (gimbal + actuators) on top of the eigenmodes
    assert md["n_static_modes"] == 6 * (len(hw.engines) + len(hw.actuators))
    assert md["n_modes_total"] == md["n_static_modes"] + md["n_cb_modes"]


@pytest.mark.parametrize("static_modes", ["RBE2", "RBE3"])
def test_craig_bampton_basis_is_bit_identical_run_to_run(hw, static_modes):
    """Exudyn's eigsh has no start vector (ARPACK would start from OS entropy): with the seeded
    start the whole basis is bit-identical, and scipy's eigsh is restored afterwards."""
    import scipy.sparse.linalg as spla
    from fem_models.mesh import to_exudyn_fem
    from multibody.exudyn_model import compute_static_modes
    original = spla.eigsh
    mesh = build_structure(hw, maxh=0.3)
    bases = []
    for _ in range(2):
        fem = to_exudyn_fem(mesh)
        ns = {s["Name"]: s for s in fem.nodeSets}
        names = [f"gimbal:{e.name}" for e in hw.engines] + [f"attach:{a.name}" for a in hw.actuators]
        compute_static_modes(fem, np.asarray(ns["clamp"]["NodeNumbers"]), [ns[n]["NodeNumbers"] for n in names],
                             [ns[n]["NodeWeights"] for n in names], 6, static_modes)
        bases.append((np.array(fem.modeBasis["matrix"]), np.array(fem.eigenValues)))
    assert spla.eigsh is original
    assert np.array_equal(bases[0][0], bases[1][0]) and np.array_equal(bases[0][1], bases[1][1])
