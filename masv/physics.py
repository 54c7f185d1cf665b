"""The physical laws shared by the formulations, each defined once with its equation number.

MASV (:mod:`masv.model`), the FE system (:mod:`fem_models.system`, :mod:`fem_models.modes`) and the
multibody model (:mod:`multibody`) call these scalar or 3x3 laws; each formulation keeps its own
assembly (SPEC 7: the Exudyn actuator right-hand side is written from the physical equations, not
from MASV's matrices).  Sign conventions of SPEC Section 2: ``[v]x w = v x w``; a small rotation
``theta`` of the engine; ``f > 0`` pushes the actuator's attach points apart.
"""
from __future__ import annotations

import numpy as np


def skew(v) -> np.ndarray:
    """``[v]x`` (3x3) with ``[v]x w = v x w``."""
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


def actuator_force(K_ac, x_i, x_a):
    """Actuator force ``f = K_ac (x_i - x_a)``, N (paper Eq. 38): the oil column and body stiffness
    ``K_ac`` (N/m) between the ideal piston position ``x_i`` and the stroke ``x_a`` (m), positive
    pushing the attach points apart.  Scalars or arrays (elementwise)."""
    return K_ac * (x_i - x_a)


def gravity_stiffness(mass: float, gravity, r_cg) -> np.ndarray:
    """Stiffness (3x3, N m/rad) of the gravity torque on a rotated engine, ``-m [g]x [r]x`` (paper Eq. 27).

    The torque of gravity about the gimbal after a small rotation ``theta`` is
    ``m [g]x [r]x theta`` (``r`` the cg from the gimbal): a stiffness of the opposite sign."""
    return -mass * (skew(gravity) @ skew(r_cg))


def follower_thrust_stiffness(thrust: float, u0) -> np.ndarray:
    """Stiffness (3x3, N/rad) of the follower thrust at the gimbal, ``F_T [u0]x`` (paper Eq. 30).

    A thrust ``F_T`` along the engine-fixed ``u0`` rotated by ``theta`` adds the force
    ``f_0 = -F_T [u0]x theta`` at the gimbal point (projected with the gimbal translation)."""
    return thrust * skew(u0)


def modal_load_stiffness(engines, gravity, idx) -> np.ndarray:
    """``K_tilde`` of SPEC 4.2 over the modes ``idx`` (modal coordinates, not symmetric):

    ``sum_e [psi_tilde^T K_n psi_tilde - m psi_beta^T [g]x [r]x psi_beta + F_T phi_0^T [u0]x psi_beta]``
    (gimbal springs, gravity Eq. 27, follower thrust Eq. 30).  ``engines`` are
    :class:`masv.modal_data.EngineModal`."""
    n = np.arange(engines[0].psi_beta.shape[1])[idx].size if len(engines) else 0
    Kt = np.zeros((n, n))
    for e in engines:
        pt = e.psi_tilde[:, idx]
        pb = e.psi_beta[:, idx]
        Kt += pt.T @ e.K_n @ pt
        Kt += pb.T @ gravity_stiffness(e.mass, gravity, e.r_cg) @ pb
        Kt += e.phi_0[:, idx].T @ follower_thrust_stiffness(e.thrust, e.u0) @ pb
    return Kt
