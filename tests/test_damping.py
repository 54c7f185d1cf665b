"""Structural damping defined once (SPEC 4.4) and the gimbal spring-damper (SPEC 4.1), both formulations.

* The damping mapping: the FE model's damped modes (complex eigenvalues of M, C = beta K, K of the
  single-engine system, gimbals free, no loads, no actuators) against MASV's modal ratios
  ``beta omega / 2`` and against the Exudyn linearisation (Craig-Bampton body with
  ``C_red = beta K_red``, actuator connectors switched off): the same system, so the comparison is
  exact up to the Craig-Bampton truncation of the low modes.
* ``K_n``, ``D_n`` against the closed form of a rigid engine on a rotational spring-damper:
  ``omega^2 = K_n / J``, ``zeta = D_n / (2 sqrt(K_n J))``, in MASV (the FEM's gimbal modes) and in
  Exudyn (:mod:`multibody.gimbal`).
* Seeded faults the sharpened checks must catch: swapped actuator names in a V11 baseline, the
  exact residual removed (V10).
"""
from __future__ import annotations

import dataclasses

import numpy as np
import pytest
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from fem_models.damping import StructuralDamping, damping_from_dict, mass_term_coupling, stiffness_coefficient
from masv.validation import ValidationError


# -- the dataclass ---------------------------------------------------------------------------

def test_beta_gives_the_target_ratio_at_the_reference_frequency():
    d = StructuralDamping("stiffness", 0.005, 9.5).resolve()
    assert d.beta == pytest.approx(2 * 0.005 / (2 * np.pi * 9.5), rel=1e-15)
    w = 2 * np.pi * np.array([0.0, 9.5, 19.0])
    np.testing.assert_allclose(d.modal_ratios(w), [0.0, 0.005, 0.010], rtol=1e-14, atol=0)
    assert StructuralDamping("modal", 0.01).resolve().modal_ratios(w).tolist() == [0.0, 0.01, 0.01]
    assert StructuralDamping("stiffness", 0.0).resolve().beta == 0.0        # zeta = 0 stays available


@pytest.mark.parametrize("table,field", [
    ({"zeta": -0.1}, "zeta"), ({"zeta": "0.005"}, "zeta"), ({"zeta": True}, "zeta"), ({"zeta": float("nan")}, "zeta"),
    ({"f_ref_hz": -1.0}, "f_ref_hz"), ({"f_ref_hz": "pendulum"}, "f_ref_hz"), ({"model": "rayleigh"}, "model"),
    ({"alpha": 0.1}, "alpha"),
])
def test_bad_damping_tables_name_the_field(table, field):
    with pytest.raises(ValidationError) as e:
        damping_from_dict(table)
    assert e.value.field == f"analysis.damping.{field}"


def test_load_resonance_reference_needs_the_frequency():
    with pytest.raises(ValidationError):
        StructuralDamping().resolve(None)
    assert StructuralDamping().resolve(9.5).beta == pytest.approx(stiffness_coefficient(0.005, 9.5))


# -- the damping mapping on the single engine ---------------------------------------------------

@pytest.fixture(scope="module")
def free_engine():
    """Single-engine quick model without loads and without gimbal spring-damper (gimbals free),
    damped with 0.5 % at 10 Hz; FE system, modal data, MASV, and the Exudyn model."""
    from verification.cases import load_case
    from verification.formulations import build, build_exudyn, without_loads

    case = load_case("single-engine")
    hw = without_loads(case.hardware)
    hw = dataclasses.replace(hw, engines=tuple(dataclasses.replace(e, K_n=np.zeros((3, 3)), D_n=np.zeros((3, 3)))
                                               for e in hw.engines))
    case = dataclasses.replace(case, hardware=hw)
    st = dataclasses.replace(case.settings(True), damping=StructuralDamping("stiffness", 0.005, 10.0))
    f = build(case, st, exudyn=False, kinematics=False)
    ex = build_exudyn(f.mesh, hw, st, damping=f.damping)
    return f, ex


def _fe_damped_eigenvalues(system, beta, omega_near, k=10):
    """Complex eigenvalues (Im > 0, sorted by |lambda|) of M x'' + beta K x' + K x = 0 by sparse
    shift-invert on the first-order pencil: the FE model's damped modes, with no modal assumption."""
    n = system.n_dofs
    K, M = system.K.tocsc(), system.M.tocsc()
    I, Z = sp.identity(n, format="csc"), sp.csc_matrix((n, n))
    A = sp.bmat([[Z, I], [-K, -beta * K]]).tocsc()
    B = sp.bmat([[I, Z], [Z, M]]).tocsc()
    sigma = 1j * omega_near
    lu = spla.splu((A - sigma * B).astype(complex).tocsc())
    op = spla.LinearOperator(A.shape, matvec=lambda v: lu.solve(np.asarray(B @ v, complex)), dtype=complex)
    mu = spla.eigs(op, k=k, which="LM", return_eigenvectors=False, v0=np.ones(2 * n, complex))
    lam = sigma + 1 / mu
    lam = lam[lam.imag > 1.0]
    return lam[np.argsort(np.abs(lam))]


def test_fe_damped_modes_match_masv_ratios_and_exudyn(free_engine):
    from multibody.linearize import linearized_parts

    f, ex = free_engine
    md = f.modal
    beta = f.damping.beta
    n_r = md.n_rigid
    lam = _fe_damped_eigenvalues(f.system, beta, 0.9 * md.omega[n_r])
    n = 3                                          # the low elastic modes
    z_fe = -lam[:n].real / np.abs(lam[:n])
    # MASV: the exact modal ratios beta omega / 2 of the same modes (classical damping)
    np.testing.assert_allclose(md.zeta[n_r:n_r + n], z_fe, rtol=0, atol=1e-6)
    np.testing.assert_allclose(md.omega[n_r:n_r + n], np.abs(lam[:n]), rtol=1e-6)
    assert np.all(md.zeta[:n_r] == 0)              # the gimbal modes: their damping is D_n
    # Exudyn: the Craig-Bampton body with C_red = beta K_red, actuators switched off (same system)
    for it in ex.actuators.values():
        ex.mbs.SetObjectParameter(it.connector, "activeConnector", False)
    p = linearized_parts(ex)
    nz = p.M.shape[0]
    A = np.block([[np.zeros((nz, nz)), np.eye(nz)], [-np.linalg.solve(p.M, p.K), -np.linalg.solve(p.M, p.D)]])
    le = np.linalg.eigvals(A)
    le = le[le.imag > 1.0]
    le = le[np.argsort(np.abs(le))][:n]
    np.testing.assert_allclose(-le.real / np.abs(le), z_fe, rtol=0, atol=1e-6)
    # frequencies: exact to the Craig-Bampton truncation (measured 5e-8 on the first mode, 3e-6 on the next two)
    assert abs(abs(le[0]) / abs(lam[0]) - 1) < 1e-6
    np.testing.assert_allclose(np.abs(le), np.abs(lam[:n]), rtol=1e-5)


def test_a_structure_only_mass_term_would_not_be_classically_damped(free_engine):
    """Why the Rayleigh mass term is not offered (fem_models.damping): on the system modes the
    structure's mass is far from diagonal, because the engines' mass is not in it."""
    f, _ = free_engine
    from fem_models.modes import rigid_basis, solve_modes

    w2, V = solve_modes(f.system, 8)
    Phi = np.hstack([rigid_basis(f.system), V[:, f.modal.n_rigid:]])
    assert mass_term_coupling(f.system, Phi) > 1e-2


# -- the gimbal spring-damper against the closed form ----------------------------------------

GIMBAL = [(1.0e6, 1.0e4), (3.0e6, 5.0e4)]          # (K_n N m/rad, D_n N m s/rad) per gimbal axis


@pytest.mark.parametrize("k,d", GIMBAL)
def test_masv_gimbal_modes_have_the_closed_form(free_engine, k, d):
    """MASV's gimbal modes with K_n, D_n (gravity off): omega^2 = K_n / J, zeta = D_n / (2 sqrt(K_n J)),
    J the engine inertia about the gimbal axis (structure held: the rigid modes of the FEM)."""
    from verification.formulations import build_masv_model

    f, _ = free_engine
    md = f.modal
    eng = [dataclasses.replace(e, K_n=np.diag([k, k, 0.0]), D_n=np.diag([d, d, 0.0])) for e in md.engines]
    md = dataclasses.replace(md, engines=tuple(eng))
    model = build_masv_model(md, f.hardware, f.settings)
    r = np.arange(md.n_rigid)
    Kt = model.stiffness_tilde()[np.ix_(r, r)]
    Dt = model.damping_effective()[np.ix_(r, r)]
    A = np.block([[np.zeros((2, 2)), np.eye(2)], [-Kt, -Dt]])
    lam = np.linalg.eigvals(A)
    lam = np.sort_complex(lam[lam.imag > 0])
    mp = f.hardware.engines[0].mass
    IG = mp.inertia_about(np.zeros(3))
    J = np.array([a @ IG @ a for a in (f.hardware.engines[0].pitch_axis, f.hardware.engines[0].yaw_axis)])
    want = -d / (2 * J) + 1j * np.sqrt(k / J - (d / (2 * J)) ** 2)
    np.testing.assert_allclose(np.sort_complex(lam), np.sort_complex(want), rtol=1e-12)
    np.testing.assert_allclose(np.sort(np.abs(lam)), np.sort(np.sqrt(k / J)), rtol=1e-12)
    np.testing.assert_allclose(np.sort(-lam.real / np.abs(lam)), np.sort(d / (2 * np.sqrt(k * J))), rtol=1e-12)


@pytest.mark.parametrize("k,d", GIMBAL)
def test_exudyn_gimbal_spring_damper_has_the_closed_form(k, d):
    """A rigid engine (cg below the gimbal) on ground through the Cardan joint plus
    :func:`multibody.gimbal.add_gimbal_spring_damper`; K_n differs between the axes so that a
    swapped axis would show."""
    import exudyn as exu
    import exudyn.itemInterface as eii
    from exudyn.rigidBodyUtilities import RigidBodyInertia

    from multibody.gimbal import add_gimbal_spring_damper

    SC = exu.SystemContainer()
    mbs = SC.AddSystem()
    ground = mbs.AddObject(eii.ObjectGround())
    mG = mbs.AddMarker(eii.MarkerBodyRigid(bodyNumber=ground, localPosition=[0, 0, 0]))
    m, cg, Icg = 3400.0, np.array([0.0, 0.0, -1.2]), np.diag([4000.0, 5000.0, 2000.0])
    a1, a2 = np.array([0.0, 1.0, 0.0]), np.array([1.0, 0.0, 0.0])
    R = np.column_stack([a1, a2, np.cross(a1, a2)])
    body = mbs.CreateRigidBody(inertia=RigidBodyInertia(mass=m, inertiaTensor=Icg), referencePosition=list(cg),
                               gravity=[0, 0, 0], nodeType=exu.NodeType.RotationRxyz)
    mbs.CreateGenericJoint(itemNumbers=[mG, body], rotationMatrixAxes=R, constrainedAxes=[1, 1, 1, 0, 0, 1],
                           useGlobalFrame=True, show=False)
    Kn = k * (np.outer(a1, a1) + 2 * np.outer(a2, a2))       # pitch k, yaw 2k
    Dn = d * (np.outer(a1, a1) + 2 * np.outer(a2, a2))
    assert add_gimbal_spring_damper(mbs, mG, body, -cg, Kn, Dn) is not None
    mbs.Assemble()
    M, K, D = mbs.ComputeLinearizedSystem(projectIntoConstraintNullspace=True)[:3]
    A = np.block([[np.zeros((2, 2)), np.eye(2)], [-np.linalg.solve(M, K), -np.linalg.solve(M, D)]])
    lam = np.linalg.eigvals(A)
    lam = lam[lam.imag > 0]
    IG = Icg + m * (cg @ cg * np.eye(3) - np.outer(cg, cg))
    J = np.array([a1 @ IG @ a1, a2 @ IG @ a2])
    kk, dd = np.array([k, 2 * k]), np.array([d, 2 * d])
    np.testing.assert_allclose(np.sort(np.abs(lam)), np.sort(np.sqrt(kk / J)), rtol=1e-9)
    zeta = -lam.real / np.abs(lam)
    np.testing.assert_allclose(np.sort(zeta), np.sort(dd / (2 * np.sqrt(kk * J))), rtol=1e-9)


def test_no_element_without_gimbal_stiffness_or_damping():
    import exudyn as exu

    from multibody.gimbal import add_gimbal_spring_damper

    mbs = exu.SystemContainer().AddSystem()
    assert add_gimbal_spring_damper(mbs, None, None, np.zeros(3), np.zeros((3, 3)), np.zeros((3, 3))) is None


# -- seeded faults: the sharpened checks must fail ---------------------------------------------

def test_v11_swapped_actuator_names_fail():
    """Per-actuator baseline values are compared by name: two actuators whose antiresonances
    differ by 4.5e-5 (the single-engine pitch / yaw) swapped in the baseline must fail."""
    from verification.baseline import baseline_checks

    run = {"antiresonance_hz": [9.611945016674381, 9.611511331742038], "actuators": ["E1-pitch", "E1-yaw"]}
    same = dict(run)
    swapped = dict(run, actuators=["E1-yaw", "E1-pitch"])
    assert all(c.passed for c in baseline_checks(same, run))
    out = baseline_checks(swapped, run)
    assert out and not any(c.passed for c in out)
    renamed = dict(run, actuators=["E1-pitch", "E9"])
    assert not all(c.passed for c in baseline_checks(renamed, run))


def test_v10_fails_when_the_residual_is_removed(free_engine):
    """V10 requires the residual to be MORE accurate than truncation: with the residual removed
    from the modal data the two are equal and the check must fail."""
    from fem_models.modes import full_fem_frequencies_hz
    from verification.checks import CaseResult
    from verification.suite.cutoff import v10

    f, _ = free_engine
    f_ref = full_fem_frequencies_hz(f.system, f.modal.n_rigid, actuator_stiffness=f.actuator_stiffness, loads=True)
    st = dataclasses.replace(f.settings, cutoffs_hz=(100.0, 200.0))
    res = CaseResult("t", "fem")
    v10(dataclasses.replace(f, settings=st), f_ref, res)
    better = [c for c in res.checks if "more accurate" in c.quantity]
    assert better and better[0].passed, better[0].note
    no_res = dataclasses.replace(f.modal, R_res=np.zeros_like(f.modal.R_res), S_res=np.zeros_like(f.modal.S_res))
    res = CaseResult("t", "fem")
    v10(dataclasses.replace(f, settings=st, modal=no_res), f_ref, res)
    better = [c for c in res.checks if "more accurate" in c.quantity]
    assert not better[0].passed


@pytest.fixture(scope="module")
def loaded_engine():
    """The single-engine case at its quick settings: gravity, K_n, D_n, structural damping."""
    from verification.cases import load_case
    from verification.formulations import build

    case = load_case("single-engine")
    return build(case, case.settings(True), kinematics=False)


def _rebuilt_exudyn(f, hardware):
    from verification.formulations import build_exudyn, linearise

    return linearise(build_exudyn(f.mesh, hardware, f.settings, damping=f.damping))


def test_v6_catches_a_flipped_gravity_stiffness_in_exudyn(loaded_engine):
    """The Exudyn spring modes agree with the full FEM within V6_REL_EXUDYN; with the gravity
    reversed in Exudyn alone (its gravity stiffness flips sign) they must not."""
    from fem_models.modes import full_fem_frequencies_hz
    from multibody.linearize import spring_eigenfrequencies_hz
    from verification import tolerances as tol

    f = loaded_engine
    n = f.modal.n_rigid
    ref = full_fem_frequencies_hz(f.system, n, actuator_stiffness=f.actuator_stiffness, loads=True)
    ok = spring_eigenfrequencies_hz(f.exudyn, n, parts=f.linear.parts)
    assert np.max(np.abs(ok / ref - 1)) <= tol.V6_REL_EXUDYN
    flipped = _rebuilt_exudyn(f, dataclasses.replace(f.hardware, gravity=-np.asarray(f.hardware.gravity)))
    bad = spring_eigenfrequencies_hz(None, n, parts=flipped.parts)
    assert np.max(np.abs(bad / ref - 1)) > 3 * tol.V6_REL_EXUDYN


def test_v8_damping_ratios_catch_a_missing_gimbal_damper(loaded_engine):
    """V8's closed-loop damping ratios pass and fail when D_n is dropped in Exudyn.  MASV with every
    computed mode dynamic: the paper's static condensation drops K_n and the structural damping on
    the static modes (8e-4 in zeta at f_c = 100 Hz, a finding of the suite), which is not what this
    test is about."""
    from verification.checks import CaseResult
    from verification.formulations import all_modes_dynamic
    from verification.suite.closed_loop import _eigenvalues

    f = loaded_engine
    model = all_modes_dynamic(f)
    res = CaseResult("t")
    _eigenvalues(model, f.linear.ss, f.settings, res)
    zeta = [c for c in res.checks if "damping ratio" in c.quantity]
    assert zeta and all(c.passed for c in zeta), [(c.quantity, c.error) for c in zeta if not c.passed]
    hw = dataclasses.replace(f.hardware, engines=tuple(dataclasses.replace(e, D_n=np.zeros((3, 3)))
                                                       for e in f.hardware.engines))
    res = CaseResult("t")
    _eigenvalues(model, _rebuilt_exudyn(f, hw).ss, f.settings, res)
    assert not all(c.passed for c in res.checks if "damping ratio" in c.quantity)
