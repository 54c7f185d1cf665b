"""The shared physical laws (masv.physics) against closed forms and first principles."""
import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from masv.physics import actuator_force, follower_thrust_stiffness, gravity_stiffness, skew


def test_skew_is_the_cross_product():
    rng = np.random.default_rng(1)
    v, w = rng.normal(size=3), rng.normal(size=3)
    assert np.allclose(skew(v) @ w, np.cross(v, w), rtol=0, atol=1e-15)
    assert np.array_equal(skew(v), -skew(v).T)


@pytest.mark.parametrize("x_i,x_a,sign", [(1e-3, 0.0, +1), (0.0, 1e-3, -1), (2e-3, 2e-3, 0)])
def test_actuator_force_pushes_apart_when_the_piston_leads(x_i, x_a, sign):
    f = actuator_force(1.2e8, x_i, x_a)
    assert np.sign(f) == sign and f == pytest.approx(1.2e8 * (x_i - x_a), abs=0)


def test_gravity_stiffness_of_a_hanging_engine_is_m_g_L():
    """Engine of mass m with cg a distance L below the gimbal: pendulum stiffness m g L about
    both horizontal axes, nothing about the vertical (paper Eq. 27)."""
    m, g0, L = 3400.0, 9.80665, 1.25
    K = gravity_stiffness(m, [0.0, 0.0, -g0], [0.0, 0.0, -L])
    assert np.allclose(K, np.diag([m * g0 * L, m * g0 * L, 0.0]), rtol=1e-15, atol=0)
    # first principles: torque of gravity after a finite small rotation, by finite differences
    theta = 1e-7
    for axis in range(2):
        R = Rotation.from_rotvec(theta * np.eye(3)[axis]).as_matrix()
        tau = np.cross(R @ [0.0, 0.0, -L], m * np.array([0.0, 0.0, -g0]))
        assert -tau[axis] / theta == pytest.approx(K[axis, axis], rel=1e-6)


def test_follower_thrust_stiffness_is_the_rotated_thrust():
    """A thrust F_T along the engine-fixed u0, rotated by theta, changes by F_T theta x u0; the
    stiffness term is minus that force per radian (paper Eq. 30)."""
    F, u0 = 1.86e6, np.array([0.0, 0.0, 1.0])
    theta = 1e-7
    K = follower_thrust_stiffness(F, u0)
    for axis in range(3):
        R = Rotation.from_rotvec(theta * np.eye(3)[axis]).as_matrix()
        df = F * (R @ u0 - u0)
        assert np.allclose(-K[:, axis] * theta, df, rtol=1e-6, atol=F * theta**2)   # second order left out
