"""Gimbal spring and damper of one engine in the Exudyn model (SPEC 4.1: ``K_n``, ``D_n``).

The torque on the engine about its gimbal point is

    tau = -K_n theta - D_n theta_dot            (global axes, N m)

with ``theta`` the engine's rotation relative to the structure side of the gimbal (the rotation
vector ``psi_tilde eta`` of SPEC 4.2; roll is locked by the Cardan joint, so only the pitch / yaw
part of ``K_n`` acts), and the opposite torque on the structure.  This is exactly MASV's
``psi_tilde^T K_n psi_tilde`` in ``K_tilde`` and ``psi_tilde^T D_n psi_tilde`` in ``D_eff``.

Element: ``ObjectConnectorRigidBodySpringDamper`` between the structure's gimbal marker
(``MarkerSuperElementRigid``) and a ``MarkerBodyRigid`` of the engine at the gimbal point.  Both
marker frames are the global axes in the reference configuration (the structure's floating frame
is grounded with the identity orientation, the engine body's reference orientation is the
identity), so the connector's 6x6 stiffness and damping on the relative displacement and rotation
are written in global axes: rotational blocks ``K_n`` and ``D_n`` as SPEC 4.1 gives them,
translational blocks zero (the Cardan joint holds the translations).  No ``rotationMarker0/1``
(deprecated in Exudyn 1.12.244) is needed.  Exudyn's relative rotation is a small-rotation
parametrisation of ``A_0^T A_1``: equal to ``theta`` to first order, so the linearised torque is
exactly the law above; at finite angles (a few mrad in the V9 step) the difference is of second
order.
"""
from __future__ import annotations

import numpy as np

import exudyn.itemInterface as eii

from masv.validation import ValidationError


def connector_matrices(K_n, D_n) -> tuple[np.ndarray, np.ndarray]:
    """6x6 stiffness and damping of the connector (global axes): ``[[0, 0], [0, K_n]]`` and the same
    for ``D_n`` (symmetric part)."""
    out = []
    for name, X in (("K_n", K_n), ("D_n", D_n)):
        X = np.asarray(X, float)
        if X.shape != (3, 3) or not np.all(np.isfinite(X)):
            raise ValidationError(name, "expected a finite 3x3 matrix (N m/rad or N m s/rad, global axes)")
        Y = np.zeros((6, 6))
        Y[3:, 3:] = 0.5 * (X + X.T)
        out.append(Y)
    return out[0], out[1]


def add_gimbal_spring_damper(mbs, structure_marker, engine_body, gimbal_local, K_n, D_n):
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
    K_n, D_n : array (3, 3)
        Gimbal stiffness (N m/rad) and damping (N m s/rad), global axes (SPEC 4.1).
    """
    K6, D6 = connector_matrices(K_n, D_n)
    if not K6.any() and not D6.any():
        return None
    m_engine = mbs.AddMarker(eii.MarkerBodyRigid(bodyNumber=engine_body, localPosition=list(map(float, gimbal_local))))
    return mbs.AddObject(eii.ObjectConnectorRigidBodySpringDamper(
        markerNumbers=[structure_marker, m_engine], stiffness=K6, damping=D6,
        visualization=eii.VObjectConnectorRigidBodySpringDamper(show=False)))
