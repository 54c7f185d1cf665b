"""MASV modal model (SPEC 4.2): the simplex limit (V1), paper Eq. 43, a physical 2-DoF system,
many actuators, and bad input."""
import math

import numpy as np
import pytest

from masv import signals
from masv.analysis import load_resonance_frequencies_hz, pendulum_frequencies_hz
from masv.frequency import dense_frequency_response, frequency_response
from masv.model import build_masv, skew
from masv.params import ActuatorParams, RigidLoad, rs25_reference, total_stiffness
from masv.partition import load_stiffness
from masv.simplex import load_resonance_frequency_hz, pendulum_frequency_hz, simplex_modal_data, simplex_model
from tests.modal_factory import modal_from_physical, random_modal

F = np.geomspace(0.1, 200.0, 120)


def random_params(rng):
    a, load = rs25_reference()
    a = a.replace(A_p=a.A_p * rng.uniform(0.5, 2), K_ac=a.K_ac * rng.uniform(0.3, 3),
                  k_v=a.k_v * rng.uniform(0.5, 2), omega_v=a.omega_v * rng.uniform(0.5, 2),
                  zeta_v=rng.uniform(0.3, 1.0), k_d=a.k_d * rng.uniform(0, 3), tau_d=rng.uniform(0.05, 1),
                  k_tm=a.k_tm * rng.uniform(0.5, 2))
    load = RigidLoad(J_n=rng.uniform(2e3, 2e4), R=rng.uniform(0.3, 1.2), K_L=rng.uniform(1e7, 2e8),
                     K_n=rng.uniform(0, 1e5), D_n=rng.uniform(0, 5e3))
    return a, load


def sorted_eig(A):
    e = np.linalg.eigvals(A)
    return e[np.lexsort((e.imag, np.round(e.real, 6)))]


@pytest.mark.parametrize("seed", range(12))
def test_v1_masv_with_static_load_spring_is_the_simplex_model(seed):
    """One rigid mode gamma = R/sqrt(J), psi_tilde = 1/sqrt(J), R_res = 1/K_L: identical to Eqs. 15-23."""
    rng = np.random.default_rng(seed)
    a, load = (rs25_reference() if seed == 0 else random_params(rng))
    sx = simplex_model(a, load)
    m = build_masv(simplex_modal_data(load), a)
    e1, e2 = sorted_eig(sx.A), sorted_eig(m.ss.A)
    assert np.max(np.abs(e1 - e2)) <= 1e-9 * np.max(np.abs(e1))
    Hs = dense_frequency_response(sx.A, sx.B, sx.C, sx.D, F)
    H = frequency_response(m, F, [signals.command("A1")], [signals.beta("E1", "pitch"), signals.actuator_signal("x_a", "A1")])
    assert np.max(np.abs(H - Hs) / np.abs(Hs)) < 1e-9
    assert pendulum_frequencies_hz(m)[0] == pytest.approx(pendulum_frequency_hz(a, load), rel=1e-12)
    assert load_resonance_frequencies_hz(m)[0] == pytest.approx(load_resonance_frequency_hz(load), rel=1e-12)
    assert m.K_0[0, 0] == pytest.approx(total_stiffness(load.K_L, a.K_ac), rel=1e-14)


def eq43(a: ActuatorParams, modal):
    """Paper Eq. 43 for one actuator and K modes (z_d sign as Eqs. 19/43; K_tilde of SPEC 4.2)."""
    K = modal.n_modes
    g = modal.gamma[:, 0]
    e = modal.engines[0]
    pt, pb = e.psi_tilde, e.psi_beta
    Kt = pt.T @ e.K_n @ pt - e.mass * pb.T @ skew(modal.gravity) @ skew(e.r_cg) @ pb + e.thrust * e.phi_0.T @ skew(e.u0) @ pb
    D = np.diag(2 * modal.zeta * modal.omega) + pt.T @ e.D_n @ pt
    kv = a.k_v * a.omega_v**2
    A = np.zeros((4 + 2 * K, 4 + 2 * K))
    A[0, 2] = 1 / a.A_p
    A[1, 0] = a.K_ac / a.A_p
    A[1, 1] = -1 / a.tau_d
    A[1, 4:4 + K] = -a.K_ac / a.A_p * g
    A[2, 3] = 1
    A[3, 0] = -kv * a.k_d * a.K_ac / a.A_p
    A[3, 1] = kv * a.k_d / a.tau_d
    A[3, 2] = -a.omega_v**2
    A[3, 3] = -2 * a.zeta_v * a.omega_v
    A[3, 4:4 + K] = kv * (a.k_d * a.K_ac / a.A_p - a.k_fb) * g
    A[4:4 + K, 4 + K:] = np.eye(K)
    A[4 + K:, 0] = a.K_ac * g
    A[4 + K:, 4:4 + K] = -(np.diag(modal.omega**2) + a.K_ac * np.outer(g, g) + Kt)
    A[4 + K:, 4 + K:] = -D
    b = np.zeros(4 + 2 * K)
    b[3] = kv * a.k_tm
    return A, b


def test_all_modes_dynamic_without_residual_is_paper_eq43():
    rng = np.random.default_rng(7)
    md = random_modal(rng, n_engines=1, n_elastic=9, residual=False)
    md = md.__class__(md.omega, md.zeta, md.gamma[:, :1], md.actuator_names[:1], md.actuator_engine[:1],
                      md.engines, gravity=md.gravity)
    a, _ = rs25_reference()
    m = build_masv(md, a)
    A43, b43 = eq43(a, md)
    np.testing.assert_allclose(m.K_0, [[a.K_ac]], rtol=1e-15)
    scale = np.max(np.abs(A43))
    assert np.max(np.abs(m.ss.A - A43)) <= 1e-12 * scale
    np.testing.assert_allclose(m.ss.B[:, 0], b43, rtol=1e-13, atol=0)


def two_dof(J, R, m_b, k_b, K_n=0.0):
    """Rigid engine (inertia J about the gimbal, arm R) and a backup mass m_b on spring k_b that
    carries the actuator's structure end.  Coordinates q = [beta, y_b]; stroke x_a = R beta - y_b."""
    M = np.diag([J, m_b])
    K = np.diag([K_n, k_b])
    B = np.array([[R], [-1.0]])
    rel = [np.array([[0, 0], [1.0, 0], [0, 0]])]
    ab = rel
    gim = [np.zeros((3, 2))]
    Kn = np.zeros((3, 3))
    Kn[1, 1] = K_n
    md, _, _ = modal_from_physical(M, K - np.diag([K_n, 0]), B, rel, ab, gim, [{"name": "E1", "K_n": Kn}],
                                   ["A1"], ["E1"])
    return M, K, B, md


def physical_two_dof_ss(a: ActuatorParams, J, R, m_b, k_b, K_n=0.0):
    """The same system assembled directly in physical coordinates from paper Eqs. 3, 4, 12, 14."""
    kv = a.k_v * a.omega_v**2
    # state [x_i, z_d, Q, z_v, beta, y_b, beta', y_b']; f = K_ac (x_i - x_a), x_a = R beta - y_b
    A = np.zeros((8, 8))
    fx = np.array([a.K_ac, 0, 0, 0, -a.K_ac * R, a.K_ac, 0, 0])   # f as a row
    xa = np.array([0, 0, 0, 0, R, -1.0, 0, 0])
    zd_dot = np.array([0, -1 / a.tau_d, 0, 0, 0, 0, 0, 0]) + fx / a.A_p
    A[0, 2] = 1 / a.A_p
    A[1] = zd_dot
    A[2, 3] = 1
    A[3] = -kv * (a.k_fb * xa + a.k_d * zd_dot)
    A[3, 2] += -a.omega_v**2
    A[3, 3] += -2 * a.zeta_v * a.omega_v
    A[4, 6] = A[5, 7] = 1
    A[6] = (R * fx) / J
    A[6, 4] += -K_n / J
    A[7] = -fx / m_b
    A[7, 5] += -k_b / m_b
    B = np.zeros((8, 1))
    B[3, 0] = kv * a.k_tm
    C = np.vstack([np.eye(8)[4], xa])
    return A, B, C, np.zeros((2, 1))


def test_two_dof_physical_system_equals_masv_from_its_exact_modes():
    a, load = rs25_reference()
    J, R, m_b, k_b, K_n = 9e3, 0.75, 150.0, 5.7e7, 4e4
    _, _, _, md = two_dof(J, R, m_b, k_b, K_n)
    m = build_masv(md, a)
    A, B, C, D = physical_two_dof_ss(a, J, R, m_b, k_b, K_n)
    e1, e2 = sorted_eig(A), sorted_eig(m.ss.A)
    assert np.max(np.abs(e1 - e2)) <= 1e-9 * np.max(np.abs(e1))
    Hp = dense_frequency_response(A, B, C, D, F)
    H = frequency_response(m, F, ["i_c[A1]"], ["beta_pitch[E1]", "x_a[A1]"])
    assert np.max(np.abs(H - Hp) / np.abs(Hp)) < 1e-9


def test_two_dof_backup_mode_made_static_is_exactly_the_simplex():
    """C_s = gamma_2^2/omega_2^2 = (1/m_b)/(k_b/m_b) = 1/k_b: static backup mode == simplex with K_L = k_b."""
    a, _ = rs25_reference()
    J, R, m_b, k_b = 9e3, 0.75, 150.0, 5.7e7
    _, _, _, md = two_dof(J, R, m_b, k_b)
    f_b = math.sqrt(k_b / m_b) / (2 * math.pi)
    m = build_masv(md, a, cutoff_hz=0.5 * f_b)
    assert m.n_dynamic == 1
    np.testing.assert_allclose(m.C_s, [[1 / k_b]], rtol=1e-12)
    sx = simplex_model(a, RigidLoad(J_n=J, R=R, K_L=k_b))
    assert np.max(np.abs(sorted_eig(sx.A) - sorted_eig(m.ss.A))) <= 1e-9 * np.max(np.abs(sx.A))


def test_two_dof_tends_to_simplex_as_backup_mass_vanishes():
    a, _ = rs25_reference()
    J, R, k_b = 9e3, 0.75, 5.7e7
    sx = simplex_model(a, RigidLoad(J_n=J, R=R, K_L=k_b))
    ref = sorted_eig(sx.A)
    ref = ref[np.abs(ref) < 2 * np.pi * 60]          # below the servovalve: the TVC dynamics
    errs = []
    for m_b in (100.0, 10.0, 1.0, 0.1):
        _, _, _, md = two_dof(J, R, m_b, k_b)
        e = np.linalg.eigvals(build_masv(md, a).ss.A)
        errs.append(max(np.min(np.abs(e - z)) / abs(z) for z in ref))
    assert all(e2 < e1 for e1, e2 in zip(errs, errs[1:]))
    assert errs[-1] < 1e-4
    # first-order in m_b: each decade of mass buys about a decade of accuracy
    assert errs[0] / errs[-1] > 300


def four_actuator_modal(coupled: bool):
    """Two engines x two actuators. Each engine: 2 rigid gimbal modes; one shared static backup mode
    couples E1-pitch with E2-pitch when ``coupled``."""
    J, R = 9e3, 0.75
    s = 1 / math.sqrt(J)
    omega = np.array([0, 0, 0, 0, 2 * math.pi * 200.0])
    gamma = np.zeros((5, 4))
    for j in range(4):
        gamma[j, j] = R * s
    gamma[4] = [0.004, 0.0, 0.004 if coupled else 0.0, 0.0]
    from masv.modal_data import EngineModal, ModalData
    engines = []
    for e in range(2):
        pb = np.zeros((3, 5))
        pb[1, 2 * e] = s     # pitch about y
        pb[0, 2 * e + 1] = s  # yaw about x
        engines.append(EngineModal(f"E{e + 1}", pb, np.zeros((3, 5)), np.zeros((3, 5)), 0.0, np.zeros(3)))
    names = ["E1-pitch", "E1-yaw", "E2-pitch", "E2-yaw"]
    Rres = np.diag([1 / 6e7, 1 / 6e7, 1 / 6e7, 1 / 6e7])
    return ModalData(omega, np.full(5, 0.005), gamma, names, ["E1", "E1", "E2", "E2"], engines, Rres,
                     np.zeros((2, 3, 4)), gravity=(0, 0, 0))


def test_many_actuators_cross_coupling_only_through_shared_compliance():
    a, _ = rs25_reference()
    f = np.geomspace(0.5, 50, 40)
    for coupled in (False, True):
        m = build_masv(four_actuator_modal(coupled), a, cutoff_hz=50.0)
        np.testing.assert_allclose(m.K_0, m.K_0.T, rtol=0, atol=1e-12 * np.abs(m.K_0).max())
        H = frequency_response(m, f, ["i_c[E1-pitch]"], ["x_a[E1-pitch]", "x_a[E2-pitch]", "x_a[E2-yaw]", "beta_pitch[E2]"])
        direct = np.abs(H[:, 0, 0])
        assert np.all(np.abs(H[:, 2, 0]) <= 1e-12 * direct)          # no shared path to E2-yaw
        if coupled:
            assert m.K_0[0, 2] != 0
            assert np.max(np.abs(H[:, 1, 0]) / direct) > 1e-3           # E1-pitch moves E2-pitch's stroke
            assert np.max(np.abs(H[:, 3, 0])) > 0
        else:
            assert m.K_0[0, 2] == 0
            assert np.all(np.abs(H[:, 1, 0]) <= 1e-12 * direct)


def test_permuting_actuators_permutes_results():
    a, _ = rs25_reference()
    md = four_actuator_modal(True)
    perm = [2, 3, 0, 1]
    md_p = md.__class__(md.omega, md.zeta, md.gamma[:, perm], [md.actuator_names[i] for i in perm],
                        [md.actuator_engine[i] for i in perm], md.engines, md.R_res[np.ix_(perm, perm)],
                        md.S_res[:, :, perm], gravity=md.gravity)
    m1 = build_masv(md, a, cutoff_hz=50.0)
    m2 = build_masv(md_p, a, cutoff_hz=50.0)
    np.testing.assert_allclose(m2.K_0, m1.K_0[np.ix_(perm, perm)], rtol=1e-14)
    f = np.geomspace(1, 30, 10)
    names = ["E1-pitch", "E2-pitch", "E1-yaw"]
    H1 = frequency_response(m1, f, [f"i_c[{n}]" for n in names], [f"x_a[{n}]" for n in names])
    H2 = frequency_response(m2, f, [f"i_c[{n}]" for n in names], [f"x_a[{n}]" for n in names])
    np.testing.assert_allclose(H1, H2, rtol=1e-9, atol=1e-12 * np.abs(H1).max())
    np.testing.assert_allclose(np.sort(load_stiffness(md, 1.0)), np.sort(load_stiffness(md_p, 1.0)), rtol=1e-14)


def test_gravity_stiffens_a_hanging_engine():
    """Gravity torque on a hanging engine: K = m g h about each horizontal axis (SPEC 4.2 sign)."""
    rng = np.random.default_rng(3)
    md = random_modal(rng, n_engines=1, n_elastic=0, gravity=True, thrust=False, gimbal=False, residual=False)
    # rigid-only model with pure gimbal modes: psi_beta = psi_tilde = I/sqrt(Jt) on (pitch=y, yaw=x)
    from masv.modal_data import EngineModal, ModalData
    Jt, mass, h = 9e3, 3400.0, 1.2
    pb = np.zeros((3, 2))
    pb[1, 0] = pb[0, 1] = 1 / math.sqrt(Jt)
    e = EngineModal("E1", pb, np.zeros((3, 2)), np.zeros((3, 2)), mass, [0, 0, -h])
    md = ModalData([0.0, 0.0], [0, 0], np.eye(2) * 1e-9, ["A", "B"], ["E1", "E1"], [e], gravity=(0, 0, -9.80665))
    a, _ = rs25_reference()
    m = build_masv(md, a)
    np.testing.assert_allclose(np.diag(m.stiffness_tilde()), mass * 9.80665 * h / Jt, rtol=1e-14)
    assert md.n_rigid == 2


def test_follower_thrust_term_sign():
    """K_tilde thrust term F_T phi_0^T [u0]x psi_beta: a gimbal translating +x per unit rotation about
    +y feels the thrust tilt the same way; the term is antisymmetric-free only in that pairing."""
    from masv.modal_data import EngineModal, ModalData
    pb = np.array([[0.0], [1.0], [0.0]])
    p0 = np.array([[1.0], [0.0], [0.0]])
    e = EngineModal("E1", pb, np.zeros((3, 1)), p0, 0.0, np.zeros(3), thrust=1000.0, u0=[0, 0, 1])
    md = ModalData([0.0], [0.0], [[1e-9]], ["A"], ["E1"], [e], gravity=(0, 0, 0))
    a, _ = rs25_reference()
    m = build_masv(md, a)
    # rotation theta about y tilts +z thrust to F_T (theta x z) = F_T theta (+x): generalised force
    # phi_0^T f = +F_T theta, i.e. K_tilde = -F_T (destabilising for this geometry)
    assert m.stiffness_tilde()[0, 0] == pytest.approx(-1000.0)


def test_load_stiffness_convergence_limits_and_monotonicity():
    """Paper Fig. 6 / Eq. 52: with the exact residual, K_s at a cutoff below every elastic mode is the
    exact load stiffness; the static-above-f_c K_s can only grow as f_c passes modes; the
    modes-up-to-f_c K_s can only fall as modes are added and stays above the exact value (the
    residual is a positive compliance)."""
    from masv.partition import load_stiffness_convergence

    md = random_modal(np.random.default_rng(7), n_engines=2, n_elastic=12)
    nr = md.n_rigid
    f_el = md.frequencies_hz[nr:]
    conv = load_stiffness_convergence(md, np.concatenate([[0.5 * f_el[0]], f_el * 1.0001]))
    C_all = np.diag(md.R_res) + (md.gamma[nr:] ** 2 / (md.omega[nr:] ** 2)[:, None]).sum(axis=0)
    np.testing.assert_allclose(conv.K_s_residual[0], 1.0 / C_all, rtol=1e-12)
    np.testing.assert_allclose(conv.K_s_exact, 1.0 / C_all, rtol=1e-12)
    assert np.all(np.diff(conv.K_s_residual, axis=0) >= -1e-9 * conv.K_s_residual[1:])
    assert np.all(np.diff(conv.K_s_cumulative[1:], axis=0) <= 1e-9 * conv.K_s_cumulative[1:-1])
    assert np.all(np.isinf(conv.K_s_cumulative[0]))               # no elastic mode below the first
    assert np.all(conv.K_s_cumulative[1:] > conv.K_s_exact)
    # all computed modes summed, no residual: the truncated estimate at f_c = 0
    np.testing.assert_allclose(conv.K_s_cumulative[-1], conv.K_s[0], rtol=1e-12)
