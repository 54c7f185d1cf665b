"""The gimbal spring-damper and the gimbal loads against the full FEM (SPEC 4.1, 4.6).

Reference: the damped eigenvalues of the full FE system itself (no modes, no Craig-Bampton), with
the actuators as springs ``K_ac`` and the gimbal damper ``D_n`` on the exact relative rotation
``psi_tilde = [a1 a2] beta`` (the gimbal angles are coordinates of the FE system, SPEC 6.3):

    (lambda^2 M + lambda D + K_t) x = 0,   K_t = K + B K_ac B^T + K_geo,   D = sum_e psi_tilde^T D_n psi_tilde

solved by shift-invert of its first-order form with one sparse factor of ``K_t + s D + s^2 M``.  The
structure is undamped (``beta = 0``) so that ``D_n`` is the only damping: the pendulum modes'
damping ratios are the ``D_n`` share.

* Exudyn's damper (``ObjectConnectorRigidBodySpringDamper`` on the Cardan joint's relative rotation)
  reproduces the full FEM's pendulum damping.
* MASV's gimbal spring and damper act on ``psi_tilde eta``; with the gimbal ports' residual vectors
  in the modal data (SPEC 4.6, the default) that is the whole relative rotation, so the pendulum
  damping ratios are the full FEM's.  The paper's form (``gimbal_residual = false``: the loads on
  the computed modes only, nothing for the structure's residual rotation at the gimbal) puts them
  0.2 % (single engine) to 1 % (hot fire) above the full FEM's.
* Hot fire: the cross path ``x_a[E1-yaw]/i_c[E1-pitch]`` is a near-cancellation of the structure's
  own coupling and the follower thrust's lateral force at the gimbal (1.86 MN/rad): each about
  3e-3 m/A at 4.8 Hz, their sum 4.8e-4.  With the gimbal loads on the computed modes only, MASV's
  cross path is 7.4 dB / 55 deg off Exudyn there; the relative-rotation port alone would leave
  0.8 dB / 9 deg; the residual vectors span the gimbal translation too (where the thrust's lateral
  force acts), and the test asks for 0.5 dB / 3 deg.
"""
from __future__ import annotations

import dataclasses

import numpy as np
import pytest
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from fem_models.damping import StructuralDamping
from fem_models.modes import arpack_start, full_fem_frequencies_hz

#: Relative agreement of the pendulum damping ratios (and frequencies) with the full FEM: Exudyn
#: reaches 7e-7 on the single engine.
PENDULUM_REL = 1e-5


def full_fem_damped_eigen(system, f_hz: float, k: int):
    """``(lambda (k,), X (nq, k))``: the damped eigenpairs of the full FE system (module docstring)
    nearest ``2 pi i f_hz``, upper half plane, sorted by ``|lambda|``; ``X`` the displacement parts."""
    K = system.stiffness(loads=True).tocsc()
    M = system.M.tocsc()
    D = sp.csr_matrix(K.shape)
    for e in system.engines:
        D = D + e.psi_tilde.T @ sp.csr_matrix(e.D_n) @ e.psi_tilde
    D = D.tocsc()
    n = K.shape[0]
    s = 2j * np.pi * f_hz
    lu = spla.splu((K + s * D + s * s * M).astype(complex).tocsc())

    def shifted_inverse(x):      # (L - s B)^-1 B x with L = [[0, I], [-K, -D]], B = diag(I, M)
        r1, r2 = x[:n], M @ x[n:]
        a = lu.solve(-r2 - (D + s * M) @ r1)
        return np.concatenate([a, r1 + s * a])

    op = spla.LinearOperator((2 * n, 2 * n), matvec=shifted_inverse, dtype=complex)
    nu, V = spla.eigs(op, k=2 * k + 2, which="LM", v0=arpack_start(2 * n).astype(complex))
    lam = s + 1 / nu
    up = np.flatnonzero(lam.imag > 0)
    up = up[np.argsort(np.abs(lam[up]))][:k]
    return lam[up], V[:n, up]


def _pendulum(ev, n: int):
    ev = ev[ev.imag > 1e-6]
    ev = ev[np.argsort(np.abs(ev))][:n]
    return np.abs(ev) / (2 * np.pi), -ev.real / np.abs(ev)


def _second_order_eigenvalues(M, K, D):
    Mi = np.linalg.inv(M)
    nz = M.shape[0]
    return np.linalg.eigvals(np.block([[np.zeros((nz, nz)), np.eye(nz)], [-Mi @ K, -Mi @ D]]))


def _undamped(case_name: str):
    from verification.cases import load_case
    from verification.formulations import build

    case = load_case(case_name)
    st = dataclasses.replace(case.settings(True), damping=StructuralDamping(zeta=0.0))
    return build(case, st, kinematics=False)


@pytest.fixture(scope="module")
def single_engine():
    """Single engine, quick settings, undamped structure (gravity, K_n, D_n on), with the full
    FEM's two pendulum modes."""
    f = _undamped("single-engine")
    lam, X = full_fem_damped_eigen(f.system, 8.0, 2)
    return f, lam, X


@pytest.mark.slow
def test_full_fem_reference_solves_its_equation_of_motion(single_engine):
    """The reference eigenpairs put back into ``(lambda^2 M + lambda D + K_t) x = 0``, and their
    ``|lambda|`` next to the undamped full-FEM frequencies (V6's reference; the damper moves them
    by O(zeta^2) = 6e-5)."""
    f, lam, X = single_engine
    K = f.system.stiffness(loads=True)
    D = sum(e.psi_tilde.T @ sp.csr_matrix(e.D_n) @ e.psi_tilde for e in f.system.engines)
    for l, x in zip(lam, X.T):
        r = l * l * (f.system.M @ x) + l * (D @ x) + K @ x
        assert np.linalg.norm(r) <= 1e-8 * np.linalg.norm(K @ x)
    undamped = full_fem_frequencies_hz(f.system, f.modal.n_rigid, actuator_stiffness=f.actuator_stiffness, loads=True)
    np.testing.assert_allclose(np.abs(lam) / (2 * np.pi), undamped, rtol=1e-4)
    assert np.all(-lam.real / np.abs(lam) > 1e-3)          # D_n = 1e4 N m s/rad: ~0.8 % of critical


@pytest.mark.slow
def test_exudyn_pendulum_damping_is_the_full_fems(single_engine):
    """Exudyn's gimbal damper acts on the true relative rotation: its pendulum modes' D_n damping
    equals the full FEM's to PENDULUM_REL."""
    f, lam, _ = single_engine
    p = f.linear.parts
    f_e, z_e = _pendulum(_second_order_eigenvalues(p.M, p.K, p.D), lam.size)
    np.testing.assert_allclose(f_e, np.abs(lam) / (2 * np.pi), rtol=PENDULUM_REL)
    np.testing.assert_allclose(z_e, -lam.real / np.abs(lam), rtol=PENDULUM_REL)


@pytest.mark.slow
def test_masv_pendulum_damping_is_the_full_fems(single_engine):
    """MASV (every computed mode dynamic, actuators frozen as springs K_ac through the exact
    residual) gives the full FEM's pendulum damping to PENDULUM_REL: the damper must act on the
    whole relative rotation, the residual included."""
    from verification.formulations import all_modes_dynamic

    f, lam, _ = single_engine
    m = all_modes_dynamic(f)
    K = m.stiffness_condensed() + m.gamma_in @ m.K_0 @ m.gamma_out.T
    f_m, z_m = _pendulum(_second_order_eigenvalues(np.eye(m.n_dynamic), K, m.damping_effective()), lam.size)
    np.testing.assert_allclose(z_m, -lam.real / np.abs(lam), rtol=PENDULUM_REL)
    np.testing.assert_allclose(f_m, np.abs(lam) / (2 * np.pi), rtol=PENDULUM_REL)


@pytest.mark.slow
def test_hot_fire_cross_path_near_its_cancellation():
    """Hot fire, undamped structure, every computed mode dynamic: MASV's cross path
    ``x_a[E1-yaw]/i_c[E1-pitch]`` follows Exudyn's within 0.5 dB / 3 deg over 2-10 Hz, where it
    is more than 60 dB below the direct path's peak (a cancellation of the structure's coupling and the follower
    thrust's lateral force at the gimbal)."""
    from masv import signals as sig
    from masv.frequency import frequency_response
    from verification.formulations import all_modes_dynamic
    from verification.suite.closed_loop import exudyn_response

    f = _undamped("core-stage-hotfire")
    freqs = np.geomspace(2.0, 10.0, 120)
    ins = [sig.command("E1-pitch")]
    outs = [sig.actuator_signal("x_a", "E1-pitch"), sig.actuator_signal("x_a", "E1-yaw")]
    Hm = frequency_response(all_modes_dynamic(f), freqs, ins, outs)[:, :, 0]
    He = exudyn_response(f.linear.ss, freqs, ins, outs)[:, :, 0]
    level = np.abs(He[:, 1]) / np.abs(He[:, 0]).max()
    assert level.max() < 1e-3          # the regime this test is about: 60 dB and more below the direct path's peak
    r = He[:, 1] / Hm[:, 1]
    assert np.abs(20 * np.log10(np.abs(r))).max() <= 0.5
    assert np.abs(np.degrees(np.angle(r))).max() <= 3.0
