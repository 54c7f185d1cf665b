"""The linear constant-matrix structure body (multibody.linear_body) against the FFRF body it stands for.

What is asserted: the marker formulas give a rigid field's own translation and rotation (closed
form); Exudyn's RBE2 static-mode coordinates are the patch motions (a signed permutation); the
Rxyz node's rotation differs from the FFRF marker's exponential map by the stated second-order
term; and the two bodies agree on the static equilibrium (within that term), on every eigenvalue
of the full linearisation (1e-7 relative) and on a V9-style step (1e-5 of peak).  Bad choices are
refused by name.
"""
from __future__ import annotations

import dataclasses

import numpy as np
import pytest
import scipy.linalg as sla

import exudyn as exu

from fem_models.configs import load_config
from fem_models.structures import build_structure
from masv.validation import ValidationError
from multibody.exudyn_model import build_exudyn_model, linear_twin
from multibody.linear_body import patch_rigid_map
from multibody.linearize import linearized_parts, state_matrices, static_equilibrium
from multibody.simulate import simulate

N_MODES = 12
BETA = 1e-4          # structural damping C = beta K (s), the verification's default kind


@pytest.fixture(scope="module")
def hw():
    return load_config("single-engine")


@pytest.fixture(scope="module")
def mesh(hw):
    return build_structure(hw)


@pytest.fixture(scope="module")
def pair(hw, mesh):
    return {b: build_exudyn_model(mesh, hw, n_modes=N_MODES, structure_body=b, stiffness_damping=BETA)
            for b in ("ffrf", "linear")}


def _skew(v):
    return np.array([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]])


def test_marker_map_returns_a_rigid_fields_translation_and_rotation():
    """``u_i = t + theta x p_i`` on any weighted patch: the map gives ``[t; theta]`` (first order)."""
    rng = np.random.default_rng(12)
    P = rng.normal(size=(30, 3))
    nodes = np.arange(5, 25)
    w = rng.uniform(0.5, 2.0, size=len(nodes))
    c = (w / w.sum()) @ P[nodes]
    cols = []
    for k in range(6):
        t, th = np.zeros(3), np.zeros(3)
        (t if k < 3 else th)[k % 3] = 1.0
        u = np.zeros((30, 3))
        u[nodes] = t + np.cross(th, P[nodes] - c)
        cols.append(u.ravel())
    R = patch_rigid_map(np.column_stack(cols), nodes, w, P)
    np.testing.assert_allclose(R, np.eye(6), atol=1e-13)


def test_exudyn_rbe2_static_modes_are_the_patch_motions(pair, hw):
    """The change of coordinates is a signed permutation: Exudyn's rotation coordinates are minus the
    patch rotations (``u_i = [p_i]x r``), the translations are the centroid's, and the eigenmodes
    are zero on every patch."""
    lin = pair["linear"]
    chk = lin.metadata["linear_body_coordinates"]
    n_patches = len(hw.engines) + len(hw.actuators)
    assert chk["is_signed_permutation"]
    assert chk["static_block_from_signed_permutation"] < 1e-12
    assert chk["negated_coordinates"] == 3 * n_patches
    assert chk["eigenmodes_on_patches"] < 1e-14
    assert chk["condition"] == pytest.approx(1.0, abs=1e-9)
    assert lin.metadata["structure_body"] == "linear" and pair["ffrf"].metadata["structure_body"] == "ffrf"
    assert lin.metadata["n_modes_total"] == pair["ffrf"].metadata["n_modes_total"]


def test_rxyz_node_rotation_differs_from_the_exponential_map_by_the_stated_second_order_term(pair):
    """``log(Rxyz(a)) = a + 1/2 (a2 a3, -a1 a3, a1 a2) + O(|a|^3)``, Exudyn's own Rxyz node."""
    lin = pair["linear"]
    it = next(iter(lin.engines.values()))
    node = lin.mbs.GetMarker(it.gimbal_marker)["nodeNumber"]
    sd = lin.mbs.systemData
    q_saved = np.array(sd.GetODE2Coordinates(exu.ConfigurationType.Current))
    i0 = lin.mbs.GetNodeODE2Index(node)
    try:
        for a in ([3e-3, -2e-3, 1e-3], [-1e-2, 4e-3, 7e-3]):
            a = np.asarray(a)
            q = q_saved.copy()
            q[i0 + 3:i0 + 6] = a
            sd.SetODE2Coordinates(q, exu.ConfigurationType.Current)
            Rm = np.asarray(lin.mbs.GetMarkerOutput(it.gimbal_marker, exu.OutputVariableType.RotationMatrix)).reshape(3, 3)
            L = sla.logm(Rm).real
            rv = np.array([L[2, 1], L[0, 2], L[1, 0]])
            second = 0.5 * np.array([a[1] * a[2], -a[0] * a[2], a[0] * a[1]])
            assert np.abs(rv - a - second).max() < 2 * np.linalg.norm(a) ** 3
            assert np.abs(rv - a).max() > 0.3 * np.abs(second).max()      # the term is really there
    finally:
        sd.SetODE2Coordinates(q_saved, exu.ConfigurationType.Current)


def _equilibrium(model):
    eq = static_equilibrium(model, tolerance=1e-14, max_iterations=10)
    mbs = model.mbs
    xa = np.array([mbs.GetObjectOutput(it.connector, exu.OutputVariableType.Distance) - it.reference_length
                   for it in model.actuators.values()])
    ang = np.array([np.asarray(mbs.GetObjectOutput(it.joint, exu.OutputVariableType.Rotation))[:2]
                    for it in model.engines.values()]).ravel()
    return eq, xa, ang


@pytest.mark.parametrize("thrust", [0.0, 1.0e6])
def test_static_equilibrium_agrees_within_the_second_order_rotation_term(hw, thrust):
    """Strokes and gimbal angles of the two bodies: equal to 1e-9 relative plus the second-order
    difference of the patch rotation (``|theta|^2 / 2`` rad, times the actuator's lever arm for a
    stroke).  With thrust the angles are 40x larger and the term is the whole difference."""
    h = dataclasses.replace(hw, engines=tuple(dataclasses.replace(e, thrust=thrust) for e in hw.engines))
    mesh = build_structure(h)
    (_, xf, af), (_, xl, al) = (_equilibrium(build_exudyn_model(mesh, h, n_modes=N_MODES, structure_body=b))
                                for b in ("ffrf", "linear"))
    lin = build_exudyn_model(mesh, h, n_modes=N_MODES, structure_body="linear")
    _equilibrium(lin)
    theta = max(np.linalg.norm(np.asarray(lin.mbs.GetNodeOutput(lin.mbs.GetMarker(it.gimbal_marker)["nodeNumber"],
                                                                  exu.OutputVariableType.Coordinates))[3:])
                for it in lin.engines.values())
    second = 0.5 * theta ** 2
    arm = max(np.linalg.norm(a.engine_point - h.engine(a.engine).gimbal) for a in h.actuators)
    assert 1e-7 < theta < 1e-4                       # a real, small patch rotation
    assert np.all(np.abs(xl - xf) <= 1e-9 * np.abs(xf) + second * arm)
    assert np.all(np.abs(al - af) <= 1e-9 * np.abs(af) + second)
    assert np.all(np.abs(xl - xf) <= 2e-8 * np.abs(xf))   # what it is in numbers: 1.2e-9 (gravity), 1.1e-8 (thrust)


def test_linearisation_eigenvalues_agree(pair):
    """Every eigenvalue of the full linearisation (ODE2 + ODE1 states, constraint null space)."""
    ev = {}
    for b, m in pair.items():
        A = state_matrices(linearized_parts(m))[0]
        e = np.linalg.eigvals(A)
        ev[b] = e[np.lexsort((np.round(e.imag, 6), np.round(e.real, 6)))]
    assert len(ev["ffrf"]) == len(ev["linear"])
    f, l = ev["ffrf"], ev["linear"]
    # pair each FFRF eigenvalue with the nearest linear one (sorting can swap near-equal pairs)
    d = np.array([np.min(np.abs(l - x)) / abs(x) for x in f])
    assert d.max() < 1e-7, d.max()


def test_step_response_agrees_and_twin_is_the_linear_body(pair, hw, tmp_path, monkeypatch):
    """A V9-style 0.1 mA step at h = 2.5e-4 s: the strokes agree within 1e-5 of peak; ``linear_twin``
    of the FFRF model is the linear body (same result as building it directly)."""
    monkeypatch.chdir(tmp_path)
    a0 = hw.actuator_names[0]
    cmd = {a0: lambda t: 1e-4}
    runs = {b: simulate(m, cmd, t_end=0.1, h=2.5e-4) for b, m in pair.items()}
    xf = runs["ffrf"].x_a[a0] - runs["ffrf"].x_a[a0][0]
    xl = runs["linear"].x_a[a0] - runs["linear"].x_a[a0][0]
    assert np.abs(xf).max() > 1e-4                                   # about a millimetre of stroke
    assert np.abs(xl - xf).max() < 1e-5 * np.abs(xf).max()
    assert runs["linear"].metadata["structure_body"] == "linear"
    twin = linear_twin(pair["ffrf"])
    assert twin.metadata["structure_body"] == "linear" and linear_twin(twin) is twin
    rt = simulate(twin, cmd, t_end=0.1, h=2.5e-4)
    np.testing.assert_allclose(rt.x_a[a0], runs["linear"].x_a[a0], rtol=0, atol=1e-12 * np.abs(xl).max())
    assert list(tmp_path.iterdir()) == []


def test_linear_body_refused_where_it_does_not_apply(hw, mesh):
    with pytest.raises(ValidationError, match="structure_body"):
        build_exudyn_model(mesh, hw, n_modes=4, structure_body="rigid")
    with pytest.raises(ValidationError, match="structure_body"):
        build_exudyn_model(mesh, hw, n_modes=4, static_modes="RBE3", structure_body="linear")
    auto = build_exudyn_model(mesh, hw, n_modes=4, static_modes="RBE3", structure_body="auto")
    assert auto.metadata["structure_body"] == "ffrf" and linear_twin(auto) is auto


def test_free_structure_keeps_ffrf():
    from tests.test_flight_boundary import free_single_engine

    free = free_single_engine()
    mesh = build_structure(free, maxh=0.3)
    with pytest.raises(ValidationError, match="structure_body"):
        build_exudyn_model(mesh, free, n_modes=4, structure_body="linear")
    m = build_exudyn_model(mesh, free, n_modes=4, structure_body="auto")
    assert m.metadata["structure_body"] == "ffrf" and linear_twin(m) is m


def test_verification_uses_the_linear_body_on_clamped_rbe2(hw, mesh):
    """``formulations.build_exudyn`` (the linear checks and V9) builds the linear body on a clamped
    RBE2 case and keeps FFRF when asked; V9's ``step_simulation`` runs on the linear twin."""
    from verification.cases import load_case
    from verification.formulations import build_exudyn
    from verification.suite import time_response

    st = load_case("single-engine").settings(quick=True)
    st = dataclasses.replace(st, cb_modes=4, step_duration=0.01)
    assert st.static_modes == "RBE2" and hw.boundary == "clamped"
    auto = build_exudyn(mesh, hw, st)
    assert auto.metadata["structure_body"] == "linear"
    ffrf = build_exudyn(mesh, hw, st, structure_body="ffrf")
    assert ffrf.metadata["structure_body"] == "ffrf"
    sim = time_response.step_simulation(ffrf, hw, st)
    assert sim.metadata["structure_body"] == "linear"


def test_nonlinear_green_run_elements_attach_to_the_linear_body_too(hw):
    """Gimbal friction, an actuator deadband and the bearing block (multibody.nonlinear, V12) on the
    linear body: a step that crosses the deadband agrees with the FFRF model within 1e-5 of peak."""
    from fem_models.hardware.nonlinear import BearingElasticity, Deadband, GimbalFriction, Nonlinear

    nl = Nonlinear(friction=GimbalFriction(1e3, 1e-3, 0.0), deadband=Deadband(2e-5),
                   bearing=BearingElasticity(5e8, block_mass=20.0, block_inertia=1.0))
    h = dataclasses.replace(hw, nonlinear=nl)
    mesh = build_structure(h, maxh=0.3)
    a0 = h.actuator_names[0]
    x = {}
    for b in ("ffrf", "linear"):
        r = simulate(build_exudyn_model(mesh, h, n_modes=8, structure_body=b), {a0: lambda t: 2e-4}, 0.1, 2.5e-4)
        x[b] = r.x_a[a0] - r.x_a[a0][0]
    assert np.abs(x["ffrf"]).max() > 50 * 2e-5                  # well past the gap
    assert np.abs(x["linear"] - x["ffrf"]).max() < 1e-5 * np.abs(x["ffrf"]).max()
