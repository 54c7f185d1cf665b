"""Gimbal spring and damper of one engine in the Exudyn model (SPEC 4.1: ``K_n``, ``D_n``).

The torque on the engine about its gimbal point is

    tau = -K_n theta - D_n theta_dot            (global axes, N m)

with ``theta`` the engine's rotation relative to the structure side of the gimbal (the rotation
vector ``psi_tilde eta`` of SPEC 4.2; roll is locked by the Cardan joint, so only the pitch / yaw
part of ``K_n`` acts), and the opposite torque on the structure.  This is exactly MASV's
``psi_tilde^T K_n psi_tilde`` in ``K_tilde`` and ``psi_tilde^T D_n psi_tilde`` in ``D_eff``.

Element: ``ObjectConnectorRigidBodySpringDamper`` between the structure's gimbal marker
(``MarkerSuperElementRigid``) and a ``MarkerBodyRigid`` of the engine at the gimbal point, both
with the joint frame ``R = [a_pitch, a_yaw, a_pitch x a_yaw]`` (columns, global axes) as
``rotationMarker0/1``.  Exudyn writes its 6x6 stiffness and damping on the relative displacement and
rotation in that joint frame, so the rotational blocks are ``R^T K_n R`` and ``R^T D_n R`` and the
translational blocks zero (the joint holds the translations).  Exudyn's relative rotation is a
small-rotation parametrisation of ``A_0^T A_1``: equal to ``theta`` to first order, so the
linearised torque is exactly the law above; at finite angles (a few mrad in the V9 step) the
difference is of second order.
"""
from __future__ import annotations

import numpy as np

import exudyn.itemInterface as eii

from masv.validation import ValidationError


def joint_frame_matrices(R, K_n, D_n) -> tuple[np.ndarray, np.ndarray]:
    """6x6 stiffness and damping of the connector in the joint frame ``R`` (3x3, columns the joint
    axes in global components): ``[[0, 0], [0, R^T K_n R]]`` and the same for ``D_n``."""
    R = np.asarray(R, float)
    if R.shape != (3, 3) or not np.allclose(R.T @ R, np.eye(3), atol=1e-12):
        raise ValidationError("gimbal axes", "expected an orthonormal joint frame [pitch, yaw, pitch x yaw]")
    out = []
    for name, X in (("K_n", K_n), ("D_n", D_n)):
        X = np.asarray(X, float)
        if X.shape != (3, 3) or not np.all(np.isfinite(X)):
            raise ValidationError(name, "expected a finite 3x3 matrix (N m/rad or N m s/rad, global axes)")
        Y = np.zeros((6, 6))
        Y[3:, 3:] = R.T @ (0.5 * (X + X.T)) @ R
        out.append(Y)
    return out[0], out[1]


def add_gimbal_spring_damper(mbs, structure_marker, engine_body, gimbal_local, R, K_n, D_n):
    """Add the gimbal spring-damper of one engine (module docstring); returns its object index, or
    None when ``K_n`` and ``D_n`` are both zero (nothing to add).

    Parameters
    ----------
    mbs : exudyn MainSystem
    structure_marker : MarkerIndex
        Rigid marker of the structure side of the gimbal (its frame is the global frame in the
        reference configuration).
    engine_body : ObjectIndex
        The engine's rigid body (reference orientation: the identity).
    gimbal_local : array (3,)
        The gimbal point in the engine body's frame (m).
    R : array (3, 3)
        Joint frame, columns ``[a_pitch, a_yaw, a_pitch x a_yaw]`` in global axes.
    K_n, D_n : array (3, 3)
        Gimbal stiffness (N m/rad) and damping (N m s/rad), global axes (SPEC 4.1).
    """
    K6, D6 = joint_frame_matrices(R, K_n, D_n)
    if not K6.any() and not D6.any():
        return None
    m_engine = mbs.AddMarker(eii.MarkerBodyRigid(bodyNumber=engine_body, localPosition=list(map(float, gimbal_local))))
    R = np.asarray(R, float)
    return mbs.AddObject(eii.ObjectConnectorRigidBodySpringDamper(
        markerNumbers=[structure_marker, m_engine], stiffness=K6, damping=D6,
        rotationMarker0=R, rotationMarker1=R, visualization=eii.VObjectConnectorRigidBodySpringDamper(show=False)))
