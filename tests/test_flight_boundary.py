"""Flight boundary conditions: a free-free structure with the vehicle's rigid-body modes.

Closed forms: the rigid-body mass matrix against the mesh's exact volume integrals plus the engines
and the payload; the inertia-relief residual against the dense sum over every elastic mode; the
centre of mass of the whole free vehicle under a thrust step, ``x = F t^2 / (2 m)``.  Agreement of
the two formulations (MASV, Exudyn) on a free single engine: spring-mode frequencies, load
stiffness, closed-loop responses.
"""
import dataclasses

import numpy as np
import pytest
import scipy.linalg as la

from fem_models.configs import load_config
from fem_models.hardware.mass import MassProperties
from fem_models.hardware.schema import hardware_from_dict
from fem_models.modes import (compute_modal_data, full_fem_frequencies_hz, rigid_basis, vehicle_mass_matrix)
from fem_models.structures import build_structure
from fem_models.system import assemble_system, rigid_body_motion
from masv.physics import skew
from masv.validation import ValidationError


PAYLOAD = MassProperties(mass=2000.0, cg=np.array([0.1, -0.05, 0.5]), inertia_cg=np.diag([400.0, 380.0, 250.0]))


def free_single_engine(payload=PAYLOAD, thrust=0.0):
    hw = load_config("single-engine")
    st = dataclasses.replace(hw.structure, boundary="free", payload=payload)
    engines = tuple(dataclasses.replace(e, thrust=thrust) for e in hw.engines) if thrust else hw.engines
    return dataclasses.replace(hw, name="single-engine-free", structure=st, gravity=np.zeros(3), engines=engines)


@pytest.fixture(scope="module")
def free():
    hw = free_single_engine()
    mesh = build_structure(hw, maxh=0.2)
    system = assemble_system(mesh, hw)
    return hw, mesh, system, compute_modal_data(system, n_modes=system.n_rigid + 14)


# -- hardware: the boundary as strictly validated data ------------------------------------------

def _table(**structure):
    import tomllib
    from fem_models.configs import config_path
    data = tomllib.loads(config_path("single-engine").read_text())
    data["structure"].update(structure)
    return data


def test_default_boundary_is_clamped():
    for name in ("single-engine", "core-stage-ambient", "core-stage-hotfire"):
        hw = load_config(name)
        assert hw.boundary == "clamped" and hw.payload is None


@pytest.mark.parametrize("structure, field, words", [
    ({"boundary": "floating"}, "hardware.structure.boundary", "clamped"),
    ({"boundary": 1}, "hardware.structure.boundary", "string"),
    ({"payload": {"mass": 1.0, "cg": [0, 0, 0], "inertia_cg": [[1, 0, 0], [0, 1, 0], [0, 0, 1]]}},
     "structure.payload", "free"),
    ({"boundary": "free", "patch_model": "rbe3"}, "structure.patch_model", "rigid"),
    ({"boundary": "free", "payload": {"mass": "1e6", "cg": [0, 0, 0], "inertia_cg": [[1, 0, 0], [0, 1, 0], [0, 0, 1]]}},
     "hardware.structure.payload.mass", "number"),
    ({"boundary": "free", "payload": {"mass": 1.0, "cg": [0, 0, 0]}}, "hardware.structure.payload", "inertia_cg"),
])
def test_bad_boundary_rejected(structure, field, words):
    with pytest.raises(ValidationError) as e:
        hardware_from_dict(_table(**structure))
    assert field in str(e.value) and words in str(e.value)


def test_flight_config_loads():
    hw = load_config("core-stage-flight")
    assert hw.boundary == "free" and hw.payload.mass == pytest.approx(1.1e6)
    assert not np.any(hw.gravity) and all(e.thrust == 0 for e in hw.engines)


# -- FE side: rigid-body modes and the closed-form rigid-body mass ------------------------------

def _tet_moments(nodes, conn):
    """Exact volume, first and second moments of straight tetrahedra (corners = first 4 nodes):
    ``int x dV = V xbar``, ``int x x^T dV = V/20 (sum_a v_a v_a^T + s s^T)``, ``s = sum_a v_a``."""
    v = nodes[conn[:, :4]]                                   # (ne, 4, 3)
    vol = np.abs(np.einsum("ij,ij->i", v[:, 1] - v[:, 0], np.cross(v[:, 2] - v[:, 0], v[:, 3] - v[:, 0]))) / 6
    s = v.sum(axis=1)
    first = (vol[:, None] * s / 4).sum(axis=0)
    second = np.einsum("e,eaj,eak->jk", vol / 20, v, v) + np.einsum("e,ej,ek->jk", vol / 20, s, s)
    return vol.sum(), first, second


def test_rigid_body_mass_matrix_closed_form(free):
    """``R^T M R`` about the origin = structure (rho x exact tet integrals) + engines + payload."""
    hw, mesh, system, _ = free
    rho = hw.structure.material.rho
    conn = mesh.elements["Tet10"]
    # the generated single-engine structure is made of boxes: straight-sided tetrahedra
    mid = mesh.nodes[conn[:, 4]]
    assert np.allclose(mid, 0.5 * (mesh.nodes[conn[:, 0]] + mesh.nodes[conn[:, 1]]), atol=1e-12)
    V, S1, S2 = _tet_moments(mesh.nodes, conn)
    m = rho * V
    mc = rho * S1
    I = rho * (np.trace(S2) * np.eye(3) - S2)
    for e in hw.engines:
        mp = e.mass
        m += mp.mass
        mc = mc + mp.mass * (e.gimbal + mp.cg)
        I = I + MassProperties(mp.mass, e.gimbal + mp.cg, mp.inertia_cg).inertia_about(np.zeros(3))
    x_i = system.interface_point
    m += PAYLOAD.mass
    mc = mc + PAYLOAD.mass * (x_i + PAYLOAD.cg)
    I = I + MassProperties(PAYLOAD.mass, x_i + PAYLOAD.cg, PAYLOAD.inertia_cg).inertia_about(np.zeros(3))
    c = mc / m
    want = np.block([[m * np.eye(3), -m * skew(c)], [m * skew(c), I]])
    got = vehicle_mass_matrix(system)
    assert np.abs(got - want).max() <= 1e-9 * np.abs(want).max()


def test_rigid_modes_found_and_exact(free):
    hw, _, system, md = free
    assert system.n_rigid == 8 and md.n_rigid == 8 and md.n_body_modes == 6 and md.n_gimbal_modes == 2
    assert np.all(md.omega[:8] == 0) and np.all(md.zeta[:8] == 0)
    Phi = rigid_basis(system)
    assert np.abs(Phi.T @ (system.M @ Phi) - np.eye(8)).max() < 1e-10
    # K Phi_r = 0 relative to the stiffness of the first elastic mode
    k_el = md.omega[8] ** 2
    assert np.abs(system.K @ Phi).max() / np.abs(system.M @ Phi).max() < 1e-9 * k_el
    # the whole vehicle's rigid motion is in the null space of K (free-free)
    R = rigid_body_motion(system)
    assert np.abs(system.K @ R).max() <= 1e-9 * abs(system.K).max()
    # the first elastic mode is well separated from zero (the solver's own values were ~0 Hz)
    assert md.frequencies_hz[8] > 50.0


def test_clamped_system_unchanged_by_the_boundary_field():
    """The default boundary builds the same matrices as before (no interface masters)."""
    hw = load_config("single-engine")
    s = assemble_system(build_structure(hw, maxh=0.3), hw)
    assert s.boundary == "clamped" and s.n_rigid == 2 and s.interface_index.size == 0


def test_inertia_relief_residual_equals_sum_over_all_elastic_modes():
    """SPEC 6.4: ``C_full = B^T P^T G P B`` (interface and gimbals held, ``P = I - M Phi_r Phi_r^T``)
    equals the dense sum over every elastic mode of the free structure, and the unique elastic
    deflection of the bordered system ``K Y = P B``, ``Phi_r^T M Y = 0``.

    Accuracy of the references (measured, 1619 DoF): the dense generalized eigh sums to 4e-11
    of the largest entry, the bordered dense LU to 4e-12; the one-factorisation residual is held
    to those (1e-12 is below what either reference can resolve on a FE model)."""
    from fem_models.modes import residual_flexibility
    hw = free_single_engine()
    system = assemble_system(build_structure(hw, maxh=0.4), hw)
    md = compute_modal_data(system, n_modes=system.n_rigid + 6)
    Kd, Md = system.K.toarray(), system.M.toarray()
    w2, V = la.eigh(Kd, Md)
    nr = system.n_rigid
    assert np.all(np.abs(w2[:nr]) < 1e-6 * w2[nr])
    g = V[:, nr:].T @ system.B
    C_all = g.T @ (g / w2[nr:, None])
    C = md.R_res + md.gamma[nr:].T @ (md.gamma[nr:] / md.omega[nr:, None] ** 2)
    assert np.abs(C - C_all).max() <= 1e-9 * np.abs(C_all).max()
    rows = np.vstack([e.psi_tilde.toarray() for e in system.engines])          # (3 n_e, nq)
    S_all = (V[:, nr:].T @ rows.T).T @ (g / w2[nr:, None])
    S = md.S_res.reshape(-1, md.n_actuators) + np.vstack([e.psi_tilde[:, nr:] for e in md.engines]) @ (
        md.gamma[nr:] / md.omega[nr:, None] ** 2)
    assert np.abs(S - S_all).max() <= 1e-9 * np.abs(S_all).max()
    # the bordered (constrained) static problem: an exact characterisation, no eigenvectors
    Phi = rigid_basis(system)
    C_BB, _, _ = residual_flexibility(system, Phi, np.zeros((system.n_dofs, 1)))
    MPhi = Md @ Phi
    PB = system.B - MPhi @ (Phi.T @ system.B)
    s = np.abs(Kd).max() / np.abs(MPhi).max()
    Aug = np.block([[Kd, s * MPhi], [s * MPhi.T, np.zeros((nr, nr))]])
    Y = la.solve(Aug, np.vstack([PB, np.zeros((nr, system.B.shape[1]))]))[:system.n_dofs]
    assert np.abs(C_BB - system.B.T @ Y).max() <= 1e-11 * np.abs(C_BB).max()


def test_inertia_relief_independent_of_the_support(free):
    """The inertia-relief flexibility does not depend on which statically determinate support is
    held: holding a gimbal patch's masters instead of the interface gives the same ``C_full``."""
    from fem_models.modes import residual_flexibility
    _, _, system, md = free
    Phi_r = rigid_basis(system)
    rows = np.zeros((system.n_dofs, 1))
    C1, _, _ = residual_flexibility(system, Phi_r, rows)
    other = system.n_free + np.arange(6)                    # the first rigid patch: gimbal:E1
    alt = dataclasses.replace(system, interface_index=other)
    C2, _, _ = residual_flexibility(alt, Phi_r, rows)
    assert np.abs(C1 - C2).max() <= 1e-9 * np.abs(C1).max()


def test_modal_file_keeps_rigid_body_count(free, tmp_path):
    from masv.modal_data import load_modal_data, save_modal_data
    md = free[3]
    p = save_modal_data(md, tmp_path / "free.npz")
    back = load_modal_data(p)
    assert back.n_body_modes == 6 and back.n_gimbal_modes == 2


def test_bad_rigid_body_count_rejected(free):
    md = free[3]
    with pytest.raises(ValidationError, match="n_body_modes"):
        dataclasses.replace(md, n_body_modes=8)


# -- MASV and Exudyn on the free single engine ---------------------------------------------------

@pytest.fixture(scope="module")
def both(free):
    from masv.model import build_masv
    from multibody.exudyn_model import build_exudyn_model
    from multibody.linearize import linearized_parts, state_space
    hw, mesh, system, md = free
    m = build_masv(md, {a.name: a.params for a in hw.actuators}, cutoff_hz=400.0, residual=True)
    ex = build_exudyn_model(mesh, hw, n_modes=14, zeta=0.0)
    parts = linearized_parts(ex)
    return hw, system, md, m, ex, parts, state_space(parts)


def test_spring_modes_agree(both):
    """Actuators as springs: the 6 rigid-body modes stay at 0 Hz in the full FEM and Exudyn; the
    pendulum and lowest elastic modes agree in all three to 0.5 %."""
    from masv.analysis import pendulum_modes
    from multibody.linearize import spring_eigenfrequencies_hz
    hw, system, md, m, ex, parts, _ = both
    K_ac = [a.params.K_ac for a in hw.actuators]
    f_fem = full_fem_frequencies_hz(system, 10, actuator_stiffness=K_ac)
    f_ex = spring_eigenfrequencies_hz(ex, 10, parts=parts)
    f_m = pendulum_modes(m).frequencies_hz[:4]
    assert ex.metadata["n_rigid"] == 8
    assert np.abs(f_fem[:6]).max() < 1e-3 * f_fem[6] and np.abs(f_ex[:6]).max() < 1e-3 * f_fem[6]
    assert np.allclose(f_m, f_fem[6:10], rtol=5e-3)
    assert np.allclose(f_ex[6:10], f_fem[6:10], rtol=5e-3)


def test_load_stiffness_inertia_relieved_agrees(both):
    from masv.partition import load_stiffness
    from multibody.linearize import static_load_compliance
    _, _, md, _, ex, parts, _ = both
    sc = static_load_compliance(ex, parts)
    assert np.allclose(sc["K_L"], load_stiffness(md, 1e-9), rtol=5e-3)
    assert np.all(np.isfinite(sc["K_L_locked"])) and np.all(sc["K_L_locked"] > 0)


def test_closed_loop_response_and_rigid_body_eigenvalues_agree(both):
    from masv.analysis import rigid_body_eigenvalues
    from masv.frequency import frequency_response
    from verification.compare import response_differences
    from verification.suite.closed_loop import exudyn_response
    hw, _, md, m, _, _, ss = both
    ev_m, ev_e = np.linalg.eigvals(m.ss.A), np.linalg.eigvals(ss.A)
    assert rigid_body_eigenvalues(ev_m, 6, md.rigid_tol_hz).sum() == 12
    assert rigid_body_eigenvalues(ev_e, 6, md.rigid_tol_hz).sum() == 12
    fr = np.geomspace(0.5, 30.0, 60)
    a = hw.actuators[0].name
    ins, outs = [f"i_c[{a}]"], [f"x_a[{a}]", "beta_pitch[E1]"]
    Hm, He = frequency_response(m, fr, ins, outs), exudyn_response(ss, fr, ins, outs)
    for k in range(2):
        db, deg, _ = response_differences(Hm[:, k, 0], He[:, k, 0], 40.0)
        assert db < 0.5 and deg < 3.0


def test_thrust_step_moves_the_centre_of_mass_as_F_over_m():
    """Free vehicle, no gravity, a thrust step F on the engine from rest: the centre of mass of
    structure + engine + payload moves as ``F t^2 / (2 m)`` (internal forces cancel), whatever the
    elastic and gimbal vibration.  The structure's centre of mass is the consistent-mass average of
    its mesh nodes (``int rho u dV = 1^T M u``, exact)."""
    import exudyn as exu
    from multibody.exudyn_model import build_exudyn_model
    F = 1.0e5
    hw = free_single_engine(thrust=F)
    mesh = build_structure(hw, maxh=0.25)
    ex = build_exudyn_model(mesh, hw, n_modes=6, zeta=0.0)
    mbs = ex.mbs
    T, h = 0.02, 2.5e-4
    ss = exu.SimulationSettings()
    ti = ss.timeIntegration
    ti.numberOfSteps, ti.endTime, ti.verboseMode = int(round(T / h)), T, 0
    ti.generalizedAlpha.spectralRadius = 0.9
    ti.generalizedAlpha.computeInitialAccelerations = True
    ti.newton.relativeTolerance, ti.newton.absoluteTolerance = 1e-8, 1e-10
    ss.linearSolver.solverType = exu.LinearSolverType.EXUdense
    ss.solution.file.write = False
    ss.show.computationTime = ss.show.statistics = False
    P0 = mesh.nodes
    w = np.asarray(mesh.M @ np.tile([1.0, 0.0, 0.0], len(P0)))[0::3]     # consistent nodal masses
    m_s = w.sum()

    def centre_of_mass():
        xs = np.array([mbs.GetObjectOutputSuperElement(ex.ffrf, exu.OutputVariableType.Position, i)
                       for i in range(len(P0))])
        parts = [(m_s, w @ xs / m_s)]
        for it in ex.engines.values():
            parts.append((it.mass, np.asarray(mbs.GetNodeOutput(it.node, exu.OutputVariableType.Position))))
        pb = ex.metadata["payload_body"]
        parts.append((hw.payload.mass, np.asarray(mbs.GetNodeOutput(mbs.GetObject(pb)["nodeNumber"],
                                                                   exu.OutputVariableType.Position))))
        m = sum(p[0] for p in parts)
        return m, sum(p[0] * p[1] for p in parts) / m

    m, c0 = centre_of_mass()
    mbs.SolveDynamic(ss, solverType=exu.DynamicSolverType.GeneralizedAlpha)
    _, c1 = centre_of_mass()
    want = F * T ** 2 / (2 * m)
    d = c1 - c0
    assert d[2] == pytest.approx(want, rel=1e-4)
    assert np.abs(d[:2]).max() < 1e-3 * want          # the thrust stays along the axis (tiny gimbal rotation)
    # the total mass seen here is the FE system's rigid-body mass (structure + engine + payload)
    system = assemble_system(mesh, hw)
    assert m == pytest.approx(vehicle_mass_matrix(system)[0, 0], rel=1e-12)


def test_free_vehicle_has_no_static_equilibrium_under_thrust():
    from multibody.exudyn_model import build_exudyn_model
    from multibody.linearize import static_equilibrium
    hw = free_single_engine(thrust=1.0e5)
    ex = build_exudyn_model(build_structure(hw, maxh=0.3), hw, n_modes=4)
    with pytest.raises(ValidationError, match="accelerates"):
        static_equilibrium(ex)


def test_case_with_free_structure_and_loads_rejected(tmp_path):
    from verification.cases import case_from_dict
    import tomllib
    from fem_models.configs import config_path
    data = tomllib.loads(config_path("core-stage-flight").read_text())
    data["gravity"] = [0.0, 0.0, -9.80665]
    with pytest.raises(ValidationError, match="gravity"):
        case_from_dict({"name": "x", "kind": "fem", "hardware": data})


@pytest.mark.slow
def test_free_single_engine_case_passes_every_check():
    """The whole suite (V3-V10) on a free single engine with a payload: every check passes, the
    rigid-body modes are checked (V3 mass, V6 frequencies, V8 eigenvalues) and V11 has no baseline
    (a finding, not a check).  The cutoff is above the first elastic mode (107 Hz free-free)."""
    import tomllib
    from fem_models.configs import config_path
    from verification.cases import case_from_dict, case_path
    from verification.runner import run_case
    hw = tomllib.loads(config_path("single-engine").read_text())
    hw["name"], hw["gravity"] = "single-engine-free", [0.0, 0.0, 0.0]
    hw["structure"].update(boundary="free", payload={"mass": 2000.0, "cg": [0.0, 0.0, 0.5],
                                                     "inertia_cg": [[400.0, 0, 0], [0, 400.0, 0], [0, 0, 250.0]]})
    doc = tomllib.loads(case_path("single-engine").read_text())
    doc.update(name="single-engine-free", hardware=hw)
    doc["analysis"]["cutoff_hz"] = 300.0
    # V10's cutoffs too: at 60-200 Hz (the clamped case's) the 107 Hz mode is static and the
    # pendulum error is 0.3-0.5 % whatever the residual (measured; the quasi-static treatment of a
    # mode near the cutoff), which V10's "residual beats truncation" and largest-cutoff checks catch
    doc["quick"]["cutoffs_hz"] = [300.0, 400.0, 600.0]
    res = run_case(case_from_dict(doc), quick=True)
    failed = [(c.id, c.quantity) for c in res.checks if not c.passed]
    assert res.error is None and failed == []
    q = [c.quantity for c in res.checks]
    assert any("free vehicle rigid-body mass" in s for s in q)
    assert any("rigid-body modes of the free vehicle" in s for s in q)
    assert any("12 rigid-body eigenvalues" in s for s in q)


def test_rigid_only_frequencies_leave_out_the_rigid_body_modes(free):
    from fem_models.modes import rigid_frequencies_hz
    hw, _, _, md = free
    fp, fl = rigid_frequencies_hz(md, [a.params.K_ac for a in hw.actuators])
    assert fp.size == fl.size == 2 and np.all(fp > 1.0) and np.all(fl > fp)
