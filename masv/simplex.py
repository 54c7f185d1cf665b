"""The simplex model: one hydraulic actuator driving a rigid engine through a load spring (paper Section 2).

State ``x = [x_i, z_d, Q, z_v, beta, beta_dot]`` (Eq. 20), input ``i_c`` (A), outputs
``y = [beta, x_a]`` (Eq. 22).  The matrices are those of paper Eqs. 21 and 23, written exactly as
printed (``C_n`` and ``D_n`` are the same gimbal damping).
"""
from __future__ import annotations

import math

import control
import numpy as np

from .params import ActuatorParams, RigidLoad, total_stiffness

STATES = ("x_i", "z_d", "Q", "z_v", "beta", "beta_dot")


def simplex_matrices(actuator: ActuatorParams, load: RigidLoad):
    """``(A, b, C)`` of paper Eqs. 21 and 23."""
    a, L = actuator, load
    K_T = total_stiffness(L.K_L, a.K_ac)
    g = a.k_v * a.omega_v**2
    A = np.zeros((6, 6))
    A[0, 2] = 1 / a.A_p
    A[1, 0] = K_T / a.A_p
    A[1, 1] = -1 / a.tau_d
    A[1, 4] = -K_T * L.R / a.A_p
    A[2, 3] = 1.0
    A[3, 0] = -g * K_T * (a.k_d / a.A_p + a.k_fb / L.K_L)
    A[3, 1] = g * a.k_d / a.tau_d
    A[3, 2] = -a.omega_v**2
    A[3, 3] = -2 * a.zeta_v * a.omega_v
    A[3, 4] = g * L.R * (a.k_d / a.A_p * K_T - a.k_fb * (1 - K_T / L.K_L))
    A[4, 5] = 1.0
    A[5, 0] = K_T * L.R / L.J_n
    A[5, 4] = -(L.K_n + K_T * L.R**2) / L.J_n
    A[5, 5] = -L.D_n / L.J_n
    b = np.zeros((6, 1))
    b[3, 0] = g * a.k_tm
    C = np.zeros((2, 6))
    C[0, 4] = 1.0
    C[1, 0] = K_T / L.K_L
    C[1, 4] = L.R * (1 - K_T / L.K_L)
    return A, b, C


def simplex_model(actuator: ActuatorParams, load: RigidLoad) -> control.StateSpace:
    """The simplex state-space model (paper Eqs. 15-23) with named signals.

    Returns
    -------
    control.StateSpace
        States ``x_i, z_d, Q, z_v, beta, beta_dot``; input ``i_c`` (A); outputs ``beta`` (rad)
        and ``x_a`` (m).
    """
    A, b, C = simplex_matrices(actuator, load)
    return control.ss(A, b, C, np.zeros((2, 1)), states=list(STATES), inputs=["i_c"],
                      outputs=["beta", "x_a"], name="simplex")


def pendulum_frequency_hz(actuator: ActuatorParams, load: RigidLoad) -> float:
    """Pendulum mode ``omega_p = sqrt((K_T R^2 + K_n)/J_n)`` in Hz (paper Eq. 9)."""
    K_T = total_stiffness(load.K_L, actuator.K_ac)
    return math.sqrt((K_T * load.R**2 + load.K_n) / load.J_n) / (2 * math.pi)


def load_resonance_frequency_hz(load: RigidLoad) -> float:
    """Load resonance ``omega_L = sqrt((K_L R^2 + K_n)/J_n)`` in Hz (paper Eq. 10)."""
    return math.sqrt((load.K_L * load.R**2 + load.K_n) / load.J_n) / (2 * math.pi)


def simplex_modal_data(load: RigidLoad, actuator_name: str = "A1", engine_name: str = "E1"):
    """The simplex load as MASV modal data: one rigid mode, all flexibility static (paper Section 4).

    One gimbal mode about the pitch axis ``y`` with ``eta = sqrt(J_n) beta``, so
    ``gamma = R / sqrt(J_n)`` and ``psi_tilde = 1/sqrt(J_n)``; the load spring is the exact residual
    ``R_res = 1/K_L``.  The engine carries no mass of its own (its inertia is the mode's) and the
    gimbal stiffness and damping ``K_n``, ``D_n`` act about ``y``.  ``build_masv`` of these data must
    reproduce :func:`simplex_model` exactly.
    """
    from .modal_data import EngineModal, ModalData

    s = 1.0 / math.sqrt(load.J_n)
    psi = np.array([[0.0], [s], [0.0]])
    K_n = np.zeros((3, 3))
    K_n[1, 1] = load.K_n
    D_n = np.zeros((3, 3))
    D_n[1, 1] = load.D_n
    engine = EngineModal(engine_name, psi_beta=psi, psi_0=np.zeros((3, 1)), phi_0=np.zeros((3, 1)),
                         mass=0.0, r_cg=np.zeros(3), K_n=K_n, D_n=D_n)
    return ModalData(omega=[0.0], zeta=[0.0], gamma=[[load.R * s]], actuator_names=[actuator_name],
                     actuator_engine=[engine_name], engines=[engine], R_res=[[1.0 / load.K_L]],
                     S_res=np.zeros((1, 3, 1)), provenance={"source": "simplex load (paper Section 2)"})
