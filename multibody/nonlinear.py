"""Nonlinear elements of the Exudyn TVC model (SPEC V12): friction, deadband, bearing, load spring.

The options and their parameters are :class:`fem_models.hardware.nonlinear.Nonlinear` (its
docstring has the TOML layout and the laws).  :func:`multibody.exudyn_model.build_exudyn_model`
calls this module once per element; with every option off it adds nothing and the model is
exactly the linear one.

Laws
----
* load path (deadband ``b`` then cubic spring), deflection ``d = x_i - x_a`` (> 0 pushes apart)::

      d_b = sign(d) max(|d| - b, 0)                 (deadband; d_b = d without one)
      f   = K_ac d_b + k_3 d_b^3                    (load spring; k_3 = 0 without one)

  The hydraulics see the same transmitted force (the DPF term ``f / A_p``): the backlash is a
  massless gap in the rod end, so the oil column carries what the gap transmits.
* gimbal friction about each gimbal axis, relative angular velocity ``w`` (joint frame)::

      T = -(T_c tanh(w / w_s) + c_v w)

  applied by an ``ObjectConnectorRigidBodySpringDamper`` between the structure's gimbal marker
  and the engine (or gimbal block) whose user function returns the torque in the joint frame
  (action and reaction: the structure feels the opposite torque).
* gimbal bearing: a gimbal block body at the gimbal point on the Cardan joint carries the
  actuators' engine points; the engine hangs on it through a rigid joint in translation and roll
  plus an ``ObjectConnectorRigidBodySpringDamper`` with ``K_b``/``D_b`` on the pitch and yaw
  rotations (joint frame).  The bearing is part of the structure, so the structural damping of
  SPEC 4.4 (``C = beta K_struct``) applies to it too: its damper is ``D_b + beta K_b``.  MASV's
  describing model has the same topology (``verification.describing_model.with_block``: the bearing
  deflection as an extra mode, friction on the block's rotation, ``K_n``/``D_n`` on the engine's),
  whose bearing loss is the Kelvin-Voigt ``beta`` of its static modes; without this loss the two
  formulations differ in the notch's damping whenever ``beta > 0``.  The Cardan joint's rotation sensor (``beta_pitch``/``beta_yaw`` of
  :func:`multibody.simulate.simulate`) then reads the block's rotation, not the engine's.
"""
from __future__ import annotations

import math

import numpy as np

import exudyn as exu
import exudyn.itemInterface as eii
from exudyn.rigidBodyUtilities import RigidBodyInertia

from fem_models.hardware.nonlinear import Nonlinear


def deadband(d: float, half_width: float) -> float:
    """``sign(d) max(|d| - b, 0)``, m."""
    if d > half_width:
        return d - half_width
    if d < -half_width:
        return d + half_width
    return 0.0


def load_path_force(K_ac: float, d: float, nl: Nonlinear) -> float:
    """Transmitted load-path force for deflection ``d = x_i - x_a`` (module docstring), N."""
    if nl.deadband is not None:
        d = deadband(d, nl.deadband.half_width)
    f = K_ac * d
    if nl.load_spring is not None:
        f += nl.load_spring.cubic * d ** 3
    return f


def has_load_path(nl: Nonlinear) -> bool:
    """True when the actuator force law is not the linear one."""
    return nl.deadband is not None or nl.load_spring is not None


def friction_torque(w: float, coulomb_torque: float, velocity_scale: float, viscous: float) -> float:
    """Friction torque opposing the relative angular velocity ``w`` (rad/s), N m."""
    return -(coulomb_torque * math.tanh(w / velocity_scale) + viscous * w)


def gimbal_host(mbs, nl: Nonlinear, engine_body, engine_origin, gimbal: np.ndarray, R: np.ndarray, g,
                beta: float = 0.0) -> tuple:
    """The body the Cardan joint and the actuators connect to, and its reference point.

    Without a bearing this is the engine itself (``None`` returned as origin: the caller's own).
    With one, a gimbal block at ``gimbal`` is created, the engine is hung on it (rigid
    translation and roll, ``K_b`` and ``D_b + beta K_b`` about pitch and yaw in the joint frame
    ``R``; ``beta`` the structural damping's, SPEC 4.4) and the block is returned with origin ``gimbal``.
    """
    if nl.bearing is None:
        return engine_body, None
    b = nl.bearing
    block = mbs.CreateRigidBody(inertia=RigidBodyInertia(mass=b.block_mass,
                                                         inertiaTensor=b.block_inertia * np.eye(3)),
                                referencePosition=list(gimbal), gravity=list(g),
                                nodeType=exu.NodeType.RotationRxyz, create2D=False)
    mBlock = mbs.AddMarker(eii.MarkerBodyRigid(bodyNumber=block, localPosition=[0.0, 0.0, 0.0]))
    ref_engine = np.asarray(engine_origin, float)
    mEng = mbs.AddMarker(eii.MarkerBodyRigid(bodyNumber=engine_body, localPosition=list(np.asarray(gimbal) - ref_engine)))
    mbs.AddObject(eii.ObjectJointGeneric(markerNumbers=[mBlock, mEng], constrainedAxes=[1, 1, 1, 0, 0, 1],
                                         rotationMarker0=R.tolist(), rotationMarker1=R.tolist(),
                                         visualization=eii.VObjectJointGeneric(show=False)))
    K = np.zeros((6, 6))
    D = np.zeros((6, 6))
    K[3, 3] = K[4, 4] = b.stiffness
    D[3, 3] = D[4, 4] = b.damping + beta * b.stiffness
    mbs.AddObject(eii.ObjectConnectorRigidBodySpringDamper(markerNumbers=[mBlock, mEng], stiffness=K.tolist(),
                                                           damping=D.tolist(), rotationMarker0=R.tolist(),
                                                           rotationMarker1=R.tolist(),
                                                           visualization=eii.VObjectConnectorRigidBodySpringDamper(show=False)))
    return block, np.asarray(gimbal, float)


def add_gimbal_friction(mbs, nl: Nonlinear, gimbal_marker, host_body, host_origin, gimbal: np.ndarray,
                        R: np.ndarray):
    """Friction torques about pitch and yaw between the structure's gimbal marker and the host body
    (reference point ``host_origin``; module docstring); ``None`` when friction is off."""
    if nl.friction is None:
        return None
    fr = nl.friction
    ref = np.asarray(host_origin, float)
    mHost = mbs.AddMarker(eii.MarkerBodyRigid(bodyNumber=host_body, localPosition=list(np.asarray(gimbal) - ref)))

    def torque(mbs_, t, itemNumber, displacement, rotation, velocity, angularVelocity, stiffness, damping,
               rotJ0, rotJ1, offset, _f=fr):
        # Exudyn's connector "force" is spring-like (like K u + D v, positive along the relative
        # motion; the bodies get it with restoring sign): the negative of the torque on the engine
        return [0.0, 0.0, 0.0,
                -friction_torque(angularVelocity[0], _f.coulomb_torque, _f.velocity_scale, _f.viscous),
                -friction_torque(angularVelocity[1], _f.coulomb_torque, _f.velocity_scale, _f.viscous),
                0.0]

    return mbs.AddObject(eii.ObjectConnectorRigidBodySpringDamper(
        markerNumbers=[gimbal_marker, mHost], rotationMarker0=R.tolist(), rotationMarker1=R.tolist(),
        springForceTorqueUserFunction=torque, visualization=eii.VObjectConnectorRigidBodySpringDamper(show=False)))
