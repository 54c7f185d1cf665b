"""Engine coupling, modes and exact residual flexibility (V4), calibration of the configurations."""
import dataclasses

import numpy as np
import pytest
import scipy.linalg as la

from masv.validation import ValidationError
from fem_models.configs import load_config
from fem_models.modes import compute_modal_data, rigid_frequencies_hz, full_fem_frequencies_hz
from fem_models.patches import rbe3_rows, rigid_slave_blocks
from fem_models.structures import build_structure
from fem_models.system import assemble_system


@pytest.fixture(scope="module")
def single():
    hw = load_config("single-engine")
    mesh = build_structure(hw)
    system = assemble_system(mesh, hw)
    return hw, mesh, system, compute_modal_data(system, n_modes=12)


@pytest.fixture(scope="module")
def small():
    """A coarse single-engine model for dense all-mode checks (V4)."""
    hw = load_config("single-engine")
    mesh = build_structure(hw, maxh=0.3)
    out = {}
    for pm in ("rigid", "rbe3"):
        system = assemble_system(mesh, hw, patch_model=pm)
        out[pm] = (system, compute_modal_data(system, n_modes=14))
    return hw, mesh, out


def test_system_matrices_symmetric(single):
    _, _, s, _ = single
    for A in (s.M, s.K):
        assert abs(A - A.T).max() <= 1e-12 * abs(A).max()


def test_mass_normalisation_and_sorting(single):
    _, _, s, md = single
    # rebuild Phi from gamma is not possible; check via a fresh solve of the same system
    from fem_models.modes import rigid_basis, solve_modes
    w2, V = solve_modes(s, 8)
    Phi = np.hstack([rigid_basis(s), V[:, 2:]])
    np.testing.assert_allclose(Phi.T @ (s.M @ Phi), np.eye(Phi.shape[1]), atol=1e-9)
    np.testing.assert_allclose(Phi[:, 2:].T @ (s.K @ Phi[:, 2:]), np.diag(w2[2:]), rtol=1e-8, atol=1e-6 * w2[-1])
    assert np.all(np.diff(md.omega) >= 0)


def test_exactly_two_zero_modes_per_engine(single):
    _, _, _, md = single
    assert md.n_rigid == 2 * md.n_engines
    assert np.all(md.omega[:2] == 0.0) and md.omega[2] > 2 * np.pi * 1.0


def test_rigid_gamma_is_geometric_moment_arm(single):
    hw, _, s, md = single
    for k in range(md.n_rigid):
        for j, a in enumerate(hw.actuators):
            e = s.engine(a.engine)
            en = md.engine(a.engine)
            theta = en.psi_tilde[:, k]
            # mode k rotates the engine by theta about the gimbal; the arm gives p . (theta x (b - G))
            expect = a.line_of_action @ np.cross(theta, a.engine_point - e.gimbal)
            assert md.gamma[k, j] == pytest.approx(expect, abs=1e-12)
    # and per gimbal axis: gamma = p . (axis x (b - G)) * amplitude
    a = hw.actuators[0]
    e = s.engine(a.engine)
    amp = md.engine(a.engine).psi_tilde[:, 0] @ e.axes[:, 0]
    assert md.gamma[0, 0] == pytest.approx(a.line_of_action @ np.cross(e.axes[:, 0], a.engine_point - e.gimbal) * amp, rel=1e-12)
    # the rigid modes are unit rotations normalised by the engine inertia about the gimbal axis
    J = e.mass_properties.inertia_about(np.zeros(3))
    assert amp == pytest.approx(1 / np.sqrt(e.axes[:, 0] @ J @ e.axes[:, 0]), rel=1e-9)


@pytest.mark.slow
@pytest.mark.parametrize("pm", ["rigid", "rbe3"])
def test_residual_flexibility_equals_all_mode_sum(small, pm):
    """V4: R_res + computed modes == dense sum over ALL elastic modes (1e-8)."""
    _, _, out = small
    s, md = out[pm]
    w2, V = la.eigh(s.K.toarray(), s.M.toarray())
    nr = md.n_rigid
    assert np.sum(np.abs(w2) < 1e-6 * w2[-1] * 1e-6) >= nr
    g = V[:, nr:].T @ s.B
    C_all = g.T @ (g / w2[nr:, None])
    C = md.R_res + md.gamma[nr:].T @ (md.gamma[nr:] / md.omega[nr:, None] ** 2)
    assert np.abs(C - C_all).max() <= 1e-8 * np.abs(C_all).max()
    for i, e in enumerate(s.engines):
        pt = (e.psi_tilde @ V[:, nr:])
        S_all = pt @ (g / w2[nr:, None])
        en = md.engines[i]
        S = md.S_res[i] + en.psi_tilde[:, nr:] @ (md.gamma[nr:] / md.omega[nr:, None] ** 2)
        # the gimbal-angle flexibility is small (cross terms only): the dense reference sum itself
        # carries ~1e-16 absolute rounding, so compare at 1e-7 of its largest entry
        assert np.abs(S - S_all).max() <= 1e-7 * np.abs(S_all).max()
    # computed frequencies equal the dense ones
    ne = md.n_eigenmodes
    np.testing.assert_allclose(md.omega[nr:ne] ** 2, w2[nr:ne], rtol=1e-6)


@pytest.mark.slow
@pytest.mark.parametrize("pm", ["rigid", "rbe3"])
def test_gimbal_ports_compliance_is_exact_with_the_residual_vectors(small, pm):
    """SPEC 4.6: the static compliance between every pair of gimbal-port loads (relative rotation,
    engine rotation, gimbal translation) from the computed modes and the residual vectors equals the
    dense sum over ALL elastic modes (to 1e-7 of its largest entry: the dense sum's own rounding,
    6e-16 absolute, is 6e-8 of it with the RBE3 fitting); the computed modes alone miss part of it
    (more than 1e-4 on this coarse model with 12 elastic modes, max entry error / max entry)."""
    _, _, out = small
    s, md = out[pm]
    w2, V = la.eigh(s.K.toarray(), s.M.toarray())
    nr = md.n_rigid
    rows = np.vstack([np.vstack([e.psi_tilde.toarray(), e.psi_beta.toarray(), e.phi_0.toarray()]) for e in s.engines])
    g = V[:, nr:].T @ rows.T
    C_all = g.T @ (g / w2[nr:, None])

    def modal(n):
        p = np.vstack([np.vstack([e.psi_tilde, e.psi_beta, e.phi_0]) for e in md.engines])[:, nr:n]
        return p @ (p.T / md.omega[nr:n, None] ** 2)

    assert md.n_residual_vectors > 0
    assert np.abs(modal(md.n_modes) - C_all).max() <= 1e-7 * np.abs(C_all).max()
    assert np.abs(modal(md.n_eigenmodes) - C_all).max() > 1e-4 * np.abs(C_all).max()
    for i, e in enumerate(s.engines):            # no gimbal-angle residual is left for the actuators
        assert np.abs(md.S_res[i]).max() <= 1e-9 * np.abs(e.psi_tilde @ V[:, nr:] @ (V[:, nr:].T @ s.B / w2[nr:, None])).max()


def test_rbe3_and_rigid_patch_agree_on_rigid_motion(single):
    _, mesh, _, _ = single
    ns = mesh.node_set("attach:E1-pitch")
    c = ns.centroid(mesh.nodes)
    u0, th = np.array([1e-3, -2e-3, 5e-4]), np.array([2e-3, 1e-3, -3e-3])
    u = np.zeros((mesh.n_nodes, 3))
    u[ns.nodes] = u0 + np.cross(th, mesh.nodes[ns.nodes] - c)
    np.testing.assert_allclose(rbe3_rows(ns, mesh.nodes) @ u.ravel(), np.concatenate([u0, th]), atol=1e-15)
    blocks = rigid_slave_blocks(ns, mesh.nodes)
    np.testing.assert_allclose(blocks @ np.concatenate([u0, th]), u[ns.nodes], atol=1e-15)


def test_rbe3_is_softer_than_rigid(small):
    _, _, out = small
    # full elastic compliance of each actuator: the RBE3 patch does not stiffen
    def C(md):
        nr = md.n_rigid
        return np.diag(md.R_res + md.gamma[nr:].T @ (md.gamma[nr:] / md.omega[nr:, None] ** 2))
    assert np.all(C(out["rbe3"][1]) > C(out["rigid"][1]))


def test_single_engine_load_resonance_and_pendulum(single):
    hw, _, s, md = single
    fp, fl = rigid_frequencies_hz(md, [a.params.K_ac for a in hw.actuators])
    assert np.all((6.0 < fl) & (fl < 12.0))
    assert np.all(fp < fl.min())
    # full FEM with actuators as springs: the two lowest modes are the pendulum modes
    f = full_fem_frequencies_hz(s, 3)
    np.testing.assert_allclose(f[:2], fp, rtol=0.02)


@pytest.mark.slow
def test_core_stage_ambient_and_hotfire():
    amb = load_config("core-stage-ambient")
    hot = load_config("core-stage-hotfire")
    assert [e.thrust for e in amb.engines] == [0.0] * 4 and [e.thrust for e in hot.engines] == [1.86e6] * 4
    for a, b in zip(amb.engines, hot.engines):  # the hardware differs only in thrust
        assert a.name == b.name and np.array_equal(a.gimbal, b.gimbal) and a.nozzle == b.nozzle
    for a, b in zip(amb.actuators, hot.actuators):
        assert a.name == b.name and np.array_equal(a.structure_point, b.structure_point)
        assert np.array_equal(a.engine_point, b.engine_point) and a.params == b.params
    assert amb.structure == hot.structure
    mesh = build_structure(amb)
    assert mesh.n_dofs <= 17000
    md = compute_modal_data(assemble_system(mesh, amb), n_modes=10)
    assert md.n_rigid == 8
    fp, fl = rigid_frequencies_hz(md, [a.params.K_ac for a in amb.actuators])
    assert np.all((6.0 < fl) & (fl < 12.0)) and np.all(fp < fl.min())


def test_bad_hardware_against_mesh(single):
    hw, mesh, _, _ = single
    e = dataclasses.replace(hw.engines[0], name="E9")
    acts = tuple(dataclasses.replace(a, engine="E9") for a in hw.actuators)
    with pytest.raises(ValidationError, match="gimbal:E9"):
        assemble_system(mesh, dataclasses.replace(hw, engines=(e,), actuators=acts))
    with pytest.raises(ValidationError, match="unknown engine"):
        dataclasses.replace(hw, actuators=(dataclasses.replace(hw.actuators[0], engine="nope"),))
    moved = dataclasses.replace(hw.engines[0], gimbal=np.array([0.0, 0.0, 0.01]))
    with pytest.raises(ValidationError, match="off the structure"):
        assemble_system(mesh, dataclasses.replace(hw, engines=(moved,)))
    with pytest.raises(ValidationError, match="patch_model"):
        assemble_system(mesh, hw, patch_model="glue")


def test_ks_convergence(single):
    """V10 ingredients: K_s(f_c) monotone in f_c, truncated sum stiffer than exact, exact limit at f_c = 0."""
    from fem_models.convergence import ks_convergence, plot_ks_convergence
    _, _, _, md = single
    c = ks_convergence(md)
    nr = md.n_rigid
    limit = 1.0 / (np.diag(md.R_res) + (md.gamma[nr:] ** 2 / (md.omega[nr:] ** 2)[:, None]).sum(axis=0))
    np.testing.assert_allclose(c.K_s_exact, limit, rtol=1e-12)
    np.testing.assert_allclose(c.K_s_residual[0], limit, rtol=1e-12)
    assert np.all(np.diff(c.K_s_residual, axis=0) >= -1e-6 * limit)
    assert np.all(c.K_s >= c.K_s_residual * (1 - 1e-12))
    fig = plot_ks_convergence(c)
    assert fig.axes and fig.axes[0].get_xlabel().startswith("cutoff")


def test_modal_data_is_bit_identical_run_to_run(small):
    """Seeded ARPACK start (fem_models.modes.arpack_start): two computations give the same bits."""
    _, _, out = small
    system, md = out["rigid"]
    again = compute_modal_data(system, n_modes=14)
    for name in ("omega", "zeta", "gamma", "R_res"):
        assert np.array_equal(getattr(md, name), getattr(again, name)), name
    for e, f in zip(md.engines, again.engines):
        assert np.array_equal(e.psi_beta, f.psi_beta) and np.array_equal(e.phi_0, f.phi_0)
    f1 = full_fem_frequencies_hz(system, 6)
    assert np.array_equal(f1, full_fem_frequencies_hz(system, 6))


def test_f_max_keeps_every_mode_below_it_and_only_those(small):
    """``f_max_hz`` (the FEM size sweep's setting, one factorisation reused while the solve grows):
    the kept modes are exactly those of a larger plain solve up to f_max, same frequencies."""
    _, _, out = small
    system, _ = out["rigid"]
    wide = compute_modal_data(system, n_modes=40, residual=False, gimbal_residual=False)
    f_max = 0.5 * (wide.frequencies_hz[20] + wide.frequencies_hz[21])     # between two modes
    md = compute_modal_data(system, f_max_hz=f_max, residual=False)
    eig = md.frequencies_hz[:md.n_eigenmodes]
    assert md.n_eigenmodes == 21 and eig[-1] <= f_max
    np.testing.assert_allclose(eig, wide.frequencies_hz[:21], rtol=1e-9, atol=1e-9)
    assert md.n_residual_vectors > 0 and md.frequencies_hz[md.n_eigenmodes] > f_max
