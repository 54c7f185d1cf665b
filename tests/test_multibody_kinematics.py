"""Pinocchio gimbal kinematics (multibody.kinematics) against closed forms and independent geometry.

The reference geometry here is computed without Pinocchio: Cardan rotations
``R = exp([a_1]x q_pitch) exp([a_2]x q_yaw)`` from scipy's Rotation, ``b(q) = G + R (b - G)``,
the moment-arm closed form ``p . (axis x r)`` (SPEC 6.3: ``u_b = u_G + theta x (b - G)``), the
parallel-axis theorem and the pendulum stiffness ``m g h``.
"""
from __future__ import annotations

import itertools

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from fem_models.hardware import Actuator, Engine, Hardware, MassProperties
from masv.params import actuator_preset
from masv.validation import ValidationError
from multibody.kinematics import PITCH_LIMIT, YAW_LIMIT, GimbalKinematics

G0 = 9.80665
ARM = 0.75            # m, SPEC Section 5 moment arm
PARAMS = actuator_preset("rs25")


def hanging_mass(m=3500.0, h=1.6, I=(9.0e3, 9.0e3, 2.5e3)):
    """Engine mass properties: cg a distance h straight below the gimbal."""
    return MassProperties(m, [0.0, 0.0, -h], np.diag(I))


def single_engine(tilt=0.0, mp=None, axes_angle=0.0, gimbal=(0.0, 0.0, 0.0)):
    """One engine hanging along -z; pitch/yaw actuators with moment arm ARM, roughly vertical.

    ``axes_angle`` turns the gimbal axes (and the actuator pattern) about z; ``tilt`` leans the
    actuators off the engine axis.
    """
    Rz = Rotation.from_rotvec([0.0, 0.0, axes_angle]).as_matrix()
    G = np.asarray(gimbal, float)
    pitch_axis, yaw_axis = Rz @ [0.0, 1.0, 0.0], Rz @ [1.0, 0.0, 0.0]
    e = Engine("E1", G, pitch_axis=pitch_axis, yaw_axis=yaw_axis, mass_properties=mp or hanging_mass())
    # pitch actuator sits on the yaw axis direction (arm about pitch), yaw actuator on the pitch axis direction
    b_p = G + ARM * yaw_axis + [0.0, 0.0, -1.0]
    b_y = G + ARM * pitch_axis + [0.0, 0.0, -1.0]
    a_p = b_p + [tilt, 0.3 * tilt, 1.6]
    a_y = b_y + [-0.5 * tilt, tilt, 1.6]
    acts = (Actuator("E1-pitch", "E1", a_p, b_p, PARAMS), Actuator("E1-yaw", "E1", a_y, b_y, PARAMS))
    return Hardware("single", (e,), acts)


def skewed_engine():
    """A deliberately generic single engine: turned axes, tilted actuators, offset cg, full inertia."""
    I = np.array([[9.0e3, 150.0, -300.0], [150.0, 8.5e3, 200.0], [-300.0, 200.0, 2.6e3]])
    mp = MassProperties(3300.0, [0.05, -0.03, -1.55], I)
    return single_engine(tilt=0.12, mp=mp, axes_angle=np.deg2rad(25.0), gimbal=(0.3, -0.2, 0.1))


def four_engines(d=1.8, tilt=0.08):
    """Square pattern of engines at (+-d, +-d, 0), actuators outboard, mirror-symmetric in x and y."""
    engines, acts = [], []
    for sx, sy in ((1, 1), (-1, 1), (-1, -1), (1, -1)):
        name = f"E{len(engines) + 1}"
        G = np.array([sx * d, sy * d, 0.0])
        engines.append(Engine(name, G, mass_properties=hanging_mass()))
        b_p = G + [sx * ARM, 0.0, -1.0]          # pitch (about y) actuator on the x side
        b_y = G + [0.0, sy * ARM, -1.0]          # yaw (about x) actuator on the y side
        acts.append(Actuator(f"{name}-pitch", name, b_p + [-sx * tilt, 0.0, 1.6], b_p, PARAMS))
        acts.append(Actuator(f"{name}-yaw", name, b_y + [0.0, -sy * tilt, 1.6], b_y, PARAMS))
    return Hardware("four-engine", tuple(engines), tuple(acts)), [(1, 1), (-1, 1), (-1, -1), (1, -1)]


# -- independent reference geometry ------------------------------------------------------------

def reference(hw, q):
    """Attach points, lengths, lines of action and stroke Jacobian from explicit rotations."""
    q = np.asarray(q, float)
    names = [e.name for e in hw.engines]
    m, n = len(hw.actuators), 2 * len(hw.engines)
    a = np.array([act.structure_point for act in hw.actuators])
    b = np.empty((m, 3))
    Gmat = np.zeros((m, n))
    for j, act in enumerate(hw.actuators):
        k = names.index(act.engine)
        e = hw.engines[k]
        R1 = Rotation.from_rotvec(e.pitch_axis * q[2 * k]).as_matrix()
        R2 = Rotation.from_rotvec(e.yaw_axis * q[2 * k + 1]).as_matrix()
        r = R1 @ R2 @ (act.engine_point - e.gimbal)
        b[j] = e.gimbal + r
        p = (b[j] - a[j]) / np.linalg.norm(b[j] - a[j])
        yaw_now = R1 @ e.yaw_axis                      # the yaw axis turns with pitch (Cardan)
        Gmat[j, 2 * k] = p @ np.cross(e.pitch_axis, r)
        Gmat[j, 2 * k + 1] = p @ np.cross(yaw_now, r)
    L = np.linalg.norm(b - a, axis=1)
    return a, b, L, (b - a) / L[:, None], Gmat


def sample_q(n_engines, rng, scale=1.0):
    lim = np.tile([PITCH_LIMIT, YAW_LIMIT], n_engines)
    return scale * lim * rng.uniform(-1.0, 1.0, 2 * n_engines)


HARDWARE = {"single": single_engine(), "skewed": skewed_engine(), "four": four_engines()[0]}


# -- geometry and Jacobian ---------------------------------------------------------------------

@pytest.mark.parametrize("key", sorted(HARDWARE))
def test_null_configuration_reproduces_the_hardware(key):
    hw = HARDWARE[key]
    kin = GimbalKinematics(hw)
    a, b = kin.attach_points(kin.neutral())
    np.testing.assert_allclose(a, [x.structure_point for x in hw.actuators], rtol=0, atol=1e-15)
    np.testing.assert_allclose(b, [x.engine_point for x in hw.actuators], rtol=0, atol=1e-15)
    np.testing.assert_allclose(kin.lengths(kin.neutral()), [x.length for x in hw.actuators], rtol=1e-15)
    np.testing.assert_allclose(kin.lines_of_action(kin.neutral()), [x.line_of_action for x in hw.actuators],
                               rtol=0, atol=1e-15)
    np.testing.assert_array_equal(kin.strokes(kin.neutral()), 0.0)


@pytest.mark.parametrize("key", sorted(HARDWARE))
def test_geometry_and_jacobian_match_explicit_rotations(key):
    hw = HARDWARE[key]
    kin = GimbalKinematics(hw)
    rng = np.random.default_rng(1)
    for q in [kin.neutral()] + [sample_q(len(hw.engines), rng) for _ in range(6)]:
        a, b, L, p, Gref = reference(hw, q)
        a_k, b_k = kin.attach_points(q)
        np.testing.assert_allclose(b_k, b, rtol=0, atol=1e-14)
        np.testing.assert_allclose(kin.lengths(q), L, rtol=0, atol=1e-14)
        np.testing.assert_allclose(kin.lines_of_action(q), p, rtol=0, atol=1e-14)
        np.testing.assert_allclose(kin.stroke_jacobian(q), Gref, rtol=0, atol=1e-13)


def test_moment_arms_are_the_null_stroke_jacobian():
    for hw in HARDWARE.values():
        kin = GimbalKinematics(hw)
        G = kin.stroke_jacobian(kin.neutral())
        arms = kin.moment_arms()
        for j, k in enumerate(kin.engine_of_actuator):
            np.testing.assert_allclose(G[j, 2 * k:2 * k + 2], arms[j], rtol=0, atol=1e-15)
            others = np.delete(G[j], [2 * k, 2 * k + 1])
            np.testing.assert_array_equal(others, 0.0)     # an actuator moves only its own engine
    # vertical actuators at arm ARM: exactly +-ARM about one axis and 0 about the other
    arms = GimbalKinematics(single_engine()).moment_arms()
    np.testing.assert_allclose(np.abs(arms), [[ARM, 0.0], [0.0, ARM]], rtol=0, atol=1e-15)


@pytest.mark.parametrize("key", sorted(HARDWARE))
def test_stroke_jacobian_matches_central_differences(key):
    hw = HARDWARE[key]
    kin = GimbalKinematics(hw)
    rng = np.random.default_rng(2)
    h = 1e-5
    worst = 0.0
    for q in [kin.neutral()] + [sample_q(len(hw.engines), rng) for _ in range(4)]:
        fd = np.column_stack([(kin.lengths(q + h * e) - kin.lengths(q - h * e)) / (2 * h)
                              for e in np.eye(kin.nq)])
        worst = max(worst, np.max(np.abs(kin.stroke_jacobian(q) - fd)))
    # truncation ~ h^2 L'''/6 ~ 1e-11, round-off ~ eps L / h ~ 1e-10
    assert worst < 1e-9


def test_gimbal_torques_are_the_moments_of_the_actuator_forces():
    """tau_k = axis_k . ((b - G) x f p): the moment of the force on the engine about each gimbal axis."""
    hw = skewed_engine()
    kin = GimbalKinematics(hw)
    e = hw.engines[0]
    f = np.array([1.3e5, -0.7e5])
    for q in (kin.neutral(), np.deg2rad([9.0, -7.0]), np.deg2rad([-10.5, 8.5])):
        _, b, _, p, _ = reference(hw, q)
        R1 = Rotation.from_rotvec(e.pitch_axis * q[0]).as_matrix()
        moment = sum(np.cross(b[j] - e.gimbal, f[j] * p[j]) for j in range(2))
        expected = [e.pitch_axis @ moment, (R1 @ e.yaw_axis) @ moment]
        np.testing.assert_allclose(kin.gimbal_torques(q, f), expected, rtol=1e-13, atol=1e-9)


# -- inverse kinematics --------------------------------------------------------------------------

@pytest.mark.parametrize("key", sorted(HARDWARE))
def test_inverse_kinematics_round_trip_up_to_the_gimbal_limits(key):
    hw = HARDWARE[key]
    kin = GimbalKinematics(hw)
    n_e = len(hw.engines)
    pitch = np.linspace(-PITCH_LIMIT, PITCH_LIMIT, 7)
    yaw = np.linspace(-YAW_LIMIT, YAW_LIMIT, 7)
    worst, most_iter = 0.0, 0
    for i, (qp, qy) in enumerate(itertools.product(pitch, yaw)):
        # engines get different (permuted) corners of the grid so that they are not all alike
        q = np.concatenate([[pitch[(list(pitch).index(qp) + 2 * k) % 7], yaw[(list(yaw).index(qy) + 3 * k) % 7]]
                            for k in range(n_e)])
        q_back, iters, res = kin.angles_from_strokes(kin.strokes(q), return_info=True)
        worst = max(worst, np.max(np.abs(q_back - q)))
        most_iter = max(most_iter, iters)
        assert res <= 1e-14
    assert worst <= 1e-12
    assert most_iter <= 6       # quadratic convergence: a few steps from q = 0


def test_linear_inverse_is_off_at_ten_degrees_while_newton_is_exact():
    hw = single_engine()
    kin = GimbalKinematics(hw)
    q = np.deg2rad([10.0, 8.0])
    s = kin.strokes(q)
    linear = np.linalg.solve(kin.stroke_jacobian(kin.neutral()), s)
    newton = kin.angles_from_strokes(s)
    assert np.max(np.abs(linear - q)) > 5e-3           # second-order geometry at 0.17 rad (~1e-2 rad)
    assert np.max(np.abs(newton - q)) < 1e-13
    # the linear error is second order: halving the angles quarters it
    s2 = kin.strokes(q / 2)
    linear2 = np.linalg.solve(kin.stroke_jacobian(kin.neutral()), s2)
    ratio = np.max(np.abs(linear - q)) / np.max(np.abs(linear2 - q / 2))
    assert 3.5 < ratio < 4.5


def test_inverse_kinematics_rejects_angles_beyond_the_limits_and_unreachable_strokes():
    kin = GimbalKinematics(single_engine())
    for q, word in ((np.deg2rad([11.0, 0.0]), "pitch"), (np.deg2rad([0.0, -9.0]), "yaw")):
        with pytest.raises(ValidationError, match=f"E1 {word}.*outside the gimbal limit"):
            kin.angles_from_strokes(kin.strokes(q))
    with pytest.raises(ValidationError, match="strokes"):
        kin.angles_from_strokes([5.0, -5.0])           # longer than any rotation can give
    with pytest.raises(ValidationError, match="did not converge"):
        kin.angles_from_strokes(kin.strokes(np.deg2rad([10.0, 8.0])), max_iter=1)
    with pytest.raises(ValidationError, match="strokes"):
        kin.angles_from_strokes([0.0, 0.0, 0.0])
    with pytest.raises(ValidationError, match="q"):
        kin.lengths([0.0])


# -- mass properties -----------------------------------------------------------------------------

def skew(v):
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


def _parallel_axis(mp):
    d = np.asarray(mp.cg)
    return mp.inertia_cg + mp.mass * ((d @ d) * np.eye(3) - np.outer(d, d))


@pytest.mark.parametrize("key", sorted(HARDWARE))
def test_crba_inertia_is_the_parallel_axis_inertia_about_the_gimbal_axes(key):
    hw = HARDWARE[key]
    kin = GimbalKinematics(hw)
    J = kin.engine_inertia_about_gimbal()
    M = kin.mass_matrix()
    for k, e in enumerate(hw.engines):
        A = e.axes
        np.testing.assert_allclose(J[k], A.T @ _parallel_axis(e.mass_properties) @ A, rtol=1e-13)
        off = np.delete(M[2 * k:2 * k + 2], [2 * k, 2 * k + 1], axis=1)
        np.testing.assert_array_equal(off, 0.0)          # separate trees: no inertial coupling
    np.testing.assert_allclose(M, M.T, rtol=0, atol=0)


def test_hanging_engine_inertia_closed_form():
    m, h, Ixx = 3500.0, 1.6, 9.0e3
    J = GimbalKinematics(single_engine(mp=hanging_mass(m, h, (Ixx, Ixx, 2.5e3)))).engine_inertia_about_gimbal()[0]
    np.testing.assert_allclose(J, (Ixx + m * h ** 2) * np.eye(2), rtol=1e-15)


def test_default_nozzle_inertia_matches_its_trimesh_mass_properties():
    nozzle = pytest.importorskip("fem_models.hardware.nozzle", reason="fem_models.nozzle (trimesh nozzle) not written yet")
    from fem_models.hardware import NozzleGeometry
    geom = NozzleGeometry()
    hw = single_engine()
    e = Engine("E1", [0.0, 0.0, 0.0], nozzle=geom)
    hw = Hardware("nozzle", (e,), hw.actuators)
    mp = nozzle.nozzle_mass_properties(geom, axis=np.array([0.0, 0.0, -1.0]))
    J = GimbalKinematics(hw).engine_inertia_about_gimbal()[0]
    np.testing.assert_allclose(J, e.axes.T @ _parallel_axis(mp) @ e.axes, rtol=1e-12)
    assert abs(J[0, 0] - J[1, 1]) <= 1e-9 * J[0, 0] and abs(J[0, 1]) <= 1e-9 * J[0, 0]   # axisymmetric


def test_gravity_stiffness_of_a_hanging_engine_is_m_g_h():
    m, h = 3500.0, 1.6
    K = GimbalKinematics(single_engine(mp=hanging_mass(m, h))).gravity_stiffness()
    np.testing.assert_allclose(K, m * G0 * h * np.eye(2), rtol=1e-14, atol=1e-9)


def test_gravity_stiffness_of_an_offset_cg_is_the_potential_hessian():
    """V(q) = -m g . R(q) c  =>  K_ij = -m g . (A_i A_j c) at null, A = [a]x (Cardan, i <= j)."""
    hw = skewed_engine()
    e = hw.engines[0]
    mp = e.mass_properties
    g = np.asarray(hw.gravity)
    A = [skew(ax) for ax in (e.pitch_axis, e.yaw_axis)]
    K = np.array([[-mp.mass * g @ (A[min(i, j)] @ A[max(i, j)] @ mp.cg) for j in range(2)] for i in range(2)])
    np.testing.assert_allclose(GimbalKinematics(hw).gravity_stiffness(), K, rtol=1e-12, atol=1e-8)


# -- symmetry ------------------------------------------------------------------------------------

def test_square_four_engine_layout_is_mirror_symmetric():
    hw, signs = four_engines()
    kin = GimbalKinematics(hw)
    arms = kin.moment_arms().reshape(4, 2, 2)        # engine, actuator (pitch, yaw), axis (pitch, yaw)
    ref = arms[0]
    for k, (sx, sy) in enumerate(signs):
        # mirror x -> -x flips the pitch angle, y -> -y flips yaw (axial vectors)
        flip = np.diag([sx, sy])
        np.testing.assert_allclose(arms[k], ref @ flip, rtol=0, atol=1e-15)
    # each actuator's line lies in a vertical plane normal to its gimbal axis through the gimbal,
    # so its arm is the gimbal's distance to the line, |r x p|, and the other arm vanishes
    for j, act in enumerate(hw.actuators[:2]):
        r = act.engine_point - hw.engines[0].gimbal
        np.testing.assert_allclose(abs(ref[j, j]), np.linalg.norm(np.cross(r, act.line_of_action)), rtol=1e-14)
        assert abs(ref[j, 1 - j]) < 1e-15
    untilted = GimbalKinematics(four_engines(tilt=0.0)[0]).moment_arms()
    np.testing.assert_allclose(np.abs(untilted), np.tile([[ARM, 0.0], [0.0, ARM]], (4, 1)), rtol=0, atol=1e-15)
    J = kin.engine_inertia_about_gimbal()
    np.testing.assert_allclose(J, np.broadcast_to(J[0], J.shape), rtol=1e-15)
    # mirrored angles give identical strokes at large angles too
    q1 = np.deg2rad([9.0, -6.0])
    q = np.concatenate([q1 * [sx, sy] for sx, sy in signs])
    s = kin.strokes(q).reshape(4, 2)
    np.testing.assert_allclose(s, np.broadcast_to(s[0], s.shape), rtol=0, atol=1e-15)


# -- bad inputs ----------------------------------------------------------------------------------

def _one_engine_with(acts):
    e = Engine("E1", [0.0, 0.0, 0.0], mass_properties=hanging_mass())
    return Hardware("bad", (e,), tuple(acts))


def test_engine_point_at_the_gimbal_is_rejected():
    good = single_engine().actuators[1]
    bad = Actuator("E1-pitch", "E1", [ARM, 0.0, 0.6], [0.0, 0.0, 0.0], PARAMS)
    with pytest.raises(ValidationError, match=r"actuators\[E1-pitch\].engine_point.*gimbal"):
        GimbalKinematics(_one_engine_with([bad, good]))


def test_actuator_through_the_gimbal_is_rejected():
    good = single_engine().actuators[1]
    bad = Actuator("E1-pitch", "E1", [0.0, 0.0, 0.6], [0.0, 0.0, -1.0], PARAMS)
    with pytest.raises(ValidationError, match=r"actuators\[E1-pitch\].*zero moment arm"):
        GimbalKinematics(_one_engine_with([bad, good]))


def test_parallel_moment_arms_are_rejected_as_singular():
    p = single_engine().actuators[0]
    twin = Actuator("E1-twin", "E1", p.structure_point + [0.0, 0.0, 0.2], p.engine_point, PARAMS)
    with pytest.raises(ValidationError, match=r"E1-pitch, E1-twin.*(singular stroke Jacobian|stroke Jacobian\) is singular)"):
        GimbalKinematics(_one_engine_with([p, twin]))


def test_one_actuator_engine_has_kinematics_but_no_inverse():
    kin = GimbalKinematics(_one_engine_with([single_engine().actuators[0]]))
    assert kin.stroke_jacobian(kin.neutral()).shape == (1, 2)
    with pytest.raises(ValidationError, match="exactly two per engine"):
        kin.angles_from_strokes([0.01])
