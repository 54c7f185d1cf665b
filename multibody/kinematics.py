"""Gimbal kinematics of the engines with Pinocchio (SPEC Sections 2, 6.3, 7; verification V5).

One kinematic tree per engine hangs from the universe: a universal (Cardan) joint at the gimbal
point ``G`` whose first axis (pitch, ``a_1``) is fixed to the thrust structure and whose second
axis (yaw, ``a_2``) turns with the pitch rotation, so the engine attitude is::

    R(beta) = exp([a_1]x beta_pitch) exp([a_2]x beta_yaw)         (roll about the engine axis locked)

The engine body (mass, cg, inertia from :func:`fem_models.hardware.engine_mass_properties`) is
attached to that joint.  Each actuator j has an OP_FRAME at its engine-side point ``b_j`` on the
engine joint and a frame at its structure-side point ``a_j`` on joint 0 (the structure is rigid and
fixed here; its flexibility is the FEM's business)::

    structure  a_j o-----------------o b_j(q) = G + R(q) (b_j - G)      engine pivots at G
                   L_j(q) = |b_j(q) - a_j|,  p_j(q) = (b_j(q) - a_j) / L_j(q)

Generalised coordinates ``q`` (rad): two angles per engine in hardware order,
``q = [pitch_E1, yaw_E1, pitch_E2, yaw_E2, ...]``; ``q = 0`` is the null (reference) configuration
of the hardware description.

Stroke Jacobian (the rigid-body part of the paper's actuator stroke rows, Eqs. 38-40)::

    G_jk = dL_j/dq_k = p_j . v_k(b_j) = p_j . (axis_k x (b_j - G))

where ``v_k(b_j)`` is the velocity of the point ``b_j`` itself (Pinocchio ``LOCAL_WORLD_ALIGNED``;
``WORLD`` would give the velocity of the body point at the world origin).  Actuator forces
``f`` (N, > 0 pushes a and b apart) load the gimbal with ``tau = G^T f`` (N m) by virtual work.
"""
from __future__ import annotations

import numpy as np
import pinocchio as pin

from fem_models.hardware import Hardware, engine_mass_properties
from masv.validation import ValidationError, as_array, positive

#: Gimbal travel limits, rad (SPEC Section 5: RS-25 +-10.5 deg pitch, +-8.5 deg yaw).
PITCH_LIMIT = float(np.deg2rad(10.5))
YAW_LIMIT = float(np.deg2rad(8.5))
#: Tolerance (rad) by which an inverse-kinematics solution may exceed the limits (round-off).
LIMIT_TOLERANCE = 1e-9

#: Relative threshold below which a moment arm counts as zero and a 2x2 block as singular.
_ZERO_ARM = 1e-9
_SINGULAR = 1e-9


class GimbalKinematics:
    """Pinocchio model of the gimballed engines of a :class:`~fem_models.hardware.Hardware`.

    Holds the Pinocchio ``model`` and ``data``; every method computes from its arguments and
    returns fresh arrays (never views into ``data``).

    Parameters
    ----------
    hardware : Hardware
        Engines (gimbal point, axes, mass properties) and actuators (attach points).

    Attributes
    ----------
    model, data : pinocchio.Model, pinocchio.Data
        One universal joint per engine (joint ``k + 1`` is engine ``k``), gravity from the hardware.
    nq : int
        ``2 * n_engines``.
    engine_of_actuator : ndarray of int (m,)
        Index of each actuator's engine in ``hardware.engines``.

    Raises
    ------
    ValidationError
        An actuator whose engine-side point coincides with its gimbal, an actuator with zero moment
        arm about both gimbal axes, or two actuators of one engine with parallel moment arms
        (singular stroke Jacobian); the message names the actuator(s).
    """

    def __init__(self, hardware: Hardware):
        if not isinstance(hardware, Hardware):
            raise ValidationError("hardware", f"expected a fem_models.hardware.Hardware, got {type(hardware).__name__}")
        self.hardware = hardware
        engines = hardware.engines
        names = [e.name for e in engines]
        self.nq = 2 * len(engines)
        self.engine_of_actuator = np.array([names.index(a.engine) for a in hardware.actuators], dtype=int)
        self.engine_of_actuator.setflags(write=False)
        self._check_geometry()

        model = pin.Model()
        model.name = hardware.name
        model.gravity = pin.Motion(np.asarray(hardware.gravity, float), np.zeros(3))
        self._joint_ids = []
        for e in engines:
            jm = pin.JointModelUniversal(np.asarray(e.pitch_axis, float), np.asarray(e.yaw_axis, float))
            jid = model.addJoint(0, jm, pin.SE3(np.eye(3), np.asarray(e.gimbal, float)), f"{e.name}.gimbal")
            iq = model.joints[jid].idx_q
            model.lowerPositionLimit[iq:iq + 2] = [-PITCH_LIMIT, -YAW_LIMIT]
            model.upperPositionLimit[iq:iq + 2] = [PITCH_LIMIT, YAW_LIMIT]
            mp = engine_mass_properties(e)
            model.appendBodyToJoint(jid, pin.Inertia(mp.mass, np.asarray(mp.cg, float), np.asarray(mp.inertia_cg, float)),
                                    pin.SE3.Identity())
            self._joint_ids.append(jid)
        self._frame_a = []
        self._frame_b = []
        for act, k in zip(hardware.actuators, self.engine_of_actuator):
            e = engines[k]
            self._frame_a.append(model.addFrame(pin.Frame(f"{act.name}.structure", 0,
                                                          pin.SE3(np.eye(3), np.asarray(act.structure_point, float)),
                                                          pin.FrameType.OP_FRAME)))
            self._frame_b.append(model.addFrame(pin.Frame(f"{act.name}.engine", self._joint_ids[k],
                                                          pin.SE3(np.eye(3), np.asarray(act.engine_point - e.gimbal, float)),
                                                          pin.FrameType.OP_FRAME)))
        self.model = model
        self.data = model.createData()
        self._L0 = self.lengths(self.neutral())

    # -- input checks ------------------------------------------------------------------------

    def _check_geometry(self) -> None:
        hw = self.hardware
        arms = self.moment_arms()
        for j, act in enumerate(hw.actuators):
            e = hw.engines[self.engine_of_actuator[j]]
            r = act.engine_point - e.gimbal
            scale = max(np.linalg.norm(r), act.length)
            if np.linalg.norm(r) <= _ZERO_ARM * act.length:
                raise ValidationError(f"actuators[{act.name}].engine_point",
                                      f"coincides with the gimbal of engine {e.name}: the actuator has no moment arm")
            if np.max(np.abs(arms[j])) <= _ZERO_ARM * scale:
                raise ValidationError(f"actuators[{act.name}]",
                                      f"zero moment arm about both gimbal axes of engine {e.name} "
                                      "(its line of action passes through the gimbal)")
        for k, e in enumerate(hw.engines):
            idx = np.flatnonzero(self.engine_of_actuator == k)
            if len(idx) == 2:
                _check_block(arms[idx], [hw.actuators[i].name for i in idx], e.name, "at null")

    def _q(self, q) -> np.ndarray:
        return np.array(as_array("q", q, (self.nq,)), dtype=float)

    # -- configuration -----------------------------------------------------------------------

    def neutral(self) -> np.ndarray:
        """Null configuration ``q = 0`` (rad), shape ``(nq,)``."""
        return np.zeros(self.nq)

    def q_index(self, engine: str) -> slice:
        """Slice of ``q`` holding ``(pitch, yaw)`` of the named engine."""
        k = self.hardware.engine_names.index(self.hardware.engine(engine).name)
        return slice(2 * k, 2 * k + 2)

    def _forward(self, q: np.ndarray) -> None:
        pin.computeJointJacobians(self.model, self.data, q)   # also runs forward kinematics
        pin.updateFramePlacements(self.model, self.data)

    def attach_points(self, q) -> tuple[np.ndarray, np.ndarray]:
        """Structure-side ``a`` and engine-side ``b(q)`` attach points, m, each ``(m, 3)``."""
        q = self._q(q)
        self._forward(q)
        a = np.array([self.data.oMf[f].translation for f in self._frame_a])
        b = np.array([self.data.oMf[f].translation for f in self._frame_b])
        return a, b

    def lengths(self, q) -> np.ndarray:
        """Actuator lengths ``L(q) = |b(q) - a|``, m, shape ``(m,)``."""
        a, b = self.attach_points(q)
        return np.linalg.norm(b - a, axis=1)

    def lines_of_action(self, q) -> np.ndarray:
        """Unit lines of action ``p(q) = (b(q) - a)/L(q)``, shape ``(m, 3)``."""
        a, b = self.attach_points(q)
        d = b - a
        return d / np.linalg.norm(d, axis=1)[:, None]

    def strokes(self, q) -> np.ndarray:
        """Strokes ``x_a = L(q) - L(0)``, m (positive in extension), shape ``(m,)``."""
        return self.lengths(q) - self._L0

    def _lengths_and_jacobian(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        self._forward(q)
        L = np.empty(len(self._frame_b))
        G = np.zeros((len(self._frame_b), self.nq))
        for j, (fa, fb) in enumerate(zip(self._frame_a, self._frame_b)):
            d = self.data.oMf[fb].translation - self.data.oMf[fa].translation
            L[j] = np.linalg.norm(d)
            J = pin.getFrameJacobian(self.model, self.data, fb, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
            G[j] = (d / L[j]) @ J[:3]
        return L, G

    def stroke_jacobian(self, q) -> np.ndarray:
        """Stroke Jacobian ``G = dL/dq``, m/rad, shape ``(m, nq)`` (zero outside each actuator's engine)."""
        return self._lengths_and_jacobian(self._q(q))[1]

    def moment_arms(self) -> np.ndarray:
        """Moment arms at null by the closed form ``p_j . (a_k x (b_j - G))``, m, shape ``(m, 2)``.

        Column 0 is about the actuator's engine's pitch axis, column 1 about its yaw axis; they equal
        the entries of ``stroke_jacobian(neutral())`` in that engine's columns.
        """
        hw = self.hardware
        out = np.empty((len(hw.actuators), 2))
        for j, act in enumerate(hw.actuators):
            e = hw.engines[self.engine_of_actuator[j]]
            r = act.engine_point - e.gimbal
            out[j] = [act.line_of_action @ np.cross(ax, r) for ax in (e.pitch_axis, e.yaw_axis)]
        return out

    def gimbal_torques(self, q, forces) -> np.ndarray:
        """Generalised gimbal torques ``tau = G(q)^T f``, N m, of actuator forces ``f`` (N, > 0 pushes apart)."""
        f = as_array("forces", forces, (len(self._frame_b),))
        return self.stroke_jacobian(q).T @ f

    # -- inverse kinematics ------------------------------------------------------------------

    def angles_from_strokes(self, strokes, tol: float = 1e-14, max_iter: int = 20, *,
                            return_info: bool = False):
        """Gimbal angles ``q`` whose strokes ``L(q) - L(0)`` equal ``strokes``, by Newton on ``G(q)``.

        Parameters
        ----------
        strokes : array (m,)
            Actuator strokes, m (positive in extension).
        tol : float
            Convergence when ``max |L(q) - L(0) - strokes| <= tol`` (m).
        max_iter : int
            Maximum number of Newton steps, starting from ``q = 0``.
        return_info : bool
            Also return ``(iterations, residual)`` (number of Newton steps, final max residual in m).

        Returns
        -------
        q : ndarray (nq,)
            Angles, rad, within the gimbal limits ``PITCH_LIMIT``, ``YAW_LIMIT`` (+ ``LIMIT_TOLERANCE``).

        Raises
        ------
        ValidationError
            Not exactly two actuators per engine, singular ``G(q)`` (naming the actuators), no
            convergence in ``max_iter`` steps, or a solution outside the gimbal limits.
        """
        hw = self.hardware
        s = as_array("strokes", strokes, (len(hw.actuators),))
        tol = positive("tol", tol)
        if not isinstance(max_iter, int) or max_iter < 1:
            raise ValidationError("max_iter", f"expected a positive integer, got {max_iter!r}")
        blocks = []
        for k, e in enumerate(hw.engines):
            idx = np.flatnonzero(self.engine_of_actuator == k)
            if len(idx) != 2:
                raise ValidationError("strokes", f"engine {e.name} has {len(idx)} actuator(s); the angles follow "
                                                 "from the strokes only with exactly two per engine")
            blocks.append(idx)
        target = self._L0 + s
        q = self.neutral()
        residual = np.inf
        for it in range(max_iter + 1):
            L, G = self._lengths_and_jacobian(q)
            r = L - target
            residual = float(np.max(np.abs(r)))
            if residual <= tol:
                break
            if it == max_iter:
                raise ValidationError("strokes", f"Newton did not converge in {max_iter} iterations "
                                                 f"(residual {residual:.3e} m > tol {tol:.1e} m); the strokes "
                                                 "may be outside the reachable range")
            dq = np.zeros(self.nq)
            for k, idx in enumerate(blocks):
                cols = slice(2 * k, 2 * k + 2)
                Gk = G[np.ix_(idx, range(2 * k, 2 * k + 2))]
                _check_block(Gk, [hw.actuators[i].name for i in idx], hw.engines[k].name,
                             f"at q = {np.rad2deg(q[cols])} deg")
                dq[cols] = np.linalg.solve(Gk, r[idx])
            q = q - dq
            if not np.all(np.isfinite(q)) or np.max(np.abs(q)) > 0.5 * np.pi:
                raise ValidationError("strokes", "Newton diverged (angles beyond 90 deg); the strokes are "
                                                 "outside the reachable range")
        self._check_limits(q)
        return (q, it, residual) if return_info else q

    def _check_limits(self, q: np.ndarray) -> None:
        for k, e in enumerate(self.hardware.engines):
            for i, (label, lim) in enumerate((("pitch", PITCH_LIMIT), ("yaw", YAW_LIMIT))):
                if abs(q[2 * k + i]) > lim + LIMIT_TOLERANCE:
                    raise ValidationError("strokes", f"engine {e.name} {label} = {np.rad2deg(q[2 * k + i]):.4f} deg "
                                                     f"is outside the gimbal limit +-{np.rad2deg(lim):.1f} deg")

    # -- dynamics ----------------------------------------------------------------------------

    def mass_matrix(self, q=None) -> np.ndarray:
        """Joint-space mass matrix ``M(q)`` (kg m^2, ``(nq, nq)``) by ``pin.crba``; ``q`` defaults to null."""
        q = self.neutral() if q is None else self._q(q)
        M = np.array(pin.crba(self.model, self.data, q))
        return np.triu(M) + np.triu(M, 1).T     # crba fills the upper triangle

    def engine_inertia_about_gimbal(self) -> np.ndarray:
        """Per-engine inertia about its gimbal axes at null, ``a_k^T I_G a_l``, kg m^2, shape ``(n_engines, 2, 2)``."""
        M = self.mass_matrix()
        return np.array([M[2 * k:2 * k + 2, 2 * k:2 * k + 2] for k in range(len(self.hardware.engines))])

    def gravity_stiffness(self, q=None) -> np.ndarray:
        """Gravity stiffness ``K_g = d g/d q`` (N m/rad, ``(nq, nq)``) at ``q`` (default null).

        ``g(q)`` is the generalised gravity torque in ``M q'' + g(q) = tau`` (Pinocchio
        ``computeGeneralizedGravityDerivatives``), so a hanging engine has ``K_g = m |g| |z_cg| > 0``
        (a stable pendulum) about both horizontal gimbal axes.
        """
        q = self.neutral() if q is None else self._q(q)
        return np.array(pin.computeGeneralizedGravityDerivatives(self.model, self.data, q))


def _check_block(B: np.ndarray, actuators: list, engine: str, where: str) -> None:
    """Raise if the 2x2 stroke-Jacobian block of one engine is singular."""
    sv = np.linalg.svd(B, compute_uv=False)
    if not sv[0] > 0 or sv[-1] <= _SINGULAR * sv[0]:
        raise ValidationError(f"actuators[{actuators[0]}, {actuators[1]}]",
                              f"singular stroke Jacobian of engine {engine} {where} (singular values {sv}): "
                              "the two actuators have parallel moment arms")
