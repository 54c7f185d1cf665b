"""Hydraulic servoactuator right-hand side, written from the physical equations (SPEC 4.2).

This module is deliberately independent of MASV's model assembly: it states the actuator of paper
Section 2 once more, as the Exudyn model needs it (one ``ObjectGenericODE1`` per actuator with the
four states ``[x_i, z_d, Q, z_v]`` and a spring-force user function).

Sign sketch (SPEC Section 2)::

    structure  a o----[ K_ac ]----[ piston ]----o b  engine
               x_a > 0: extension (a and b move apart),  f > 0: pushes a and b apart

Equations (paper Eqs. 3, 4, 12, 14; SPEC 4.2 fixes the sign of the DPF term)::

    f     = K_ac (x_i - x_a)                                    actuator force (Eq. 38)
    x_i'  = Q / A_p                                             ideal piston position (Eq. 3)
    z_d'  = -z_d / tau_d + f / A_p                              DPF high-pass (Eqs. 11, 12)
    Q'    = z_v                                                 servovalve (Eq. 4, 18)
    z_v'  = -2 zeta_v omega_v z_v - omega_v^2 Q + k_v omega_v^2 u
    u     = k_tm i_c(t) - k_fb x_a - k_d z_d'                   valve torque (Eq. 14)

``x_a`` is the geometric length change of the actuator (current length minus null length): in
Exudyn ``ObjectConnectorSpringDamper`` reports it as ``deltaL``.  Exudyn's connector force is
positive in *tension*, so the spring user function returns ``-f = K_ac (x_a - x_i)``.
"""
from __future__ import annotations

from typing import Callable

import numpy as np

from masv import physics
from masv.params import ActuatorParams

STATE_NAMES = ("x_i", "z_d", "Q", "z_v")


def actuator_force(params: ActuatorParams, x_i: float, x_a: float) -> float:
    """Actuator force ``f = K_ac (x_i - x_a)``, N, positive pushing the attach points apart
    (paper Eq. 38, :func:`masv.physics.actuator_force` with this actuator's ``K_ac``)."""
    return physics.actuator_force(params.K_ac, x_i, x_a)


def actuator_rhs(params: ActuatorParams, state, x_a: float, i_c: float, force: float | None = None) -> np.ndarray:
    """Time derivative of ``[x_i, z_d, Q, z_v]`` (SPEC 4.2).

    Parameters
    ----------
    params : ActuatorParams
    state : array (4,)
        ``x_i`` (m), ``z_d`` (Pa s), ``Q`` (m^3/s), ``z_v`` (m^3/s^2).
    x_a : float
        Geometric stroke (length change from null), m.
    i_c : float
        Command current, A.
    force : float, optional
        Transmitted load-path force, N, when the load path is nonlinear (:mod:`multibody.nonlinear`);
        default the linear ``K_ac (x_i - x_a)``.
    """
    x_i, z_d, Q, z_v = state
    p = params
    f = actuator_force(p, x_i, x_a) if force is None else force
    zd_dot = -z_d / p.tau_d + f / p.A_p
    u = p.k_tm * i_c - p.k_fb * x_a - p.k_d * zd_dot
    return np.array([
        Q / p.A_p,
        zd_dot,
        z_v,
        -2.0 * p.zeta_v * p.omega_v * z_v - p.omega_v**2 * Q + p.k_v * p.omega_v**2 * u,
    ])


def actuator_jacobians(params: ActuatorParams) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Exact partial derivatives of :func:`actuator_rhs`: ``(d/dstate (4x4), d/dx_a (4,), d/di_c (4,))``.

    The right-hand side is linear, so these are its coefficients; tests compare them with central
    differences of the Exudyn residuals.
    """
    p = params
    Kp = p.K_ac / p.A_p
    w2 = p.omega_v**2
    kv = p.k_v * w2
    # zd_dot = Kp x_i - z_d/tau_d - Kp x_a
    dzd = np.array([Kp, -1.0 / p.tau_d, 0.0, 0.0])
    A = np.zeros((4, 4))
    A[0, 2] = 1.0 / p.A_p
    A[1] = dzd
    A[2, 3] = 1.0
    A[3] = -kv * p.k_d * dzd
    A[3, 2] += -w2
    A[3, 3] += -2.0 * p.zeta_v * p.omega_v
    b_xa = np.array([0.0, -Kp, 0.0, kv * (-p.k_fb + p.k_d * Kp)])
    b_ic = np.array([0.0, 0.0, 0.0, kv * p.k_tm])
    return A, b_xa, b_ic


def equilibrium_state(params: ActuatorParams, f: float, x_a: float = 0.0) -> np.ndarray:
    """Steady actuator state carrying a static force ``f`` at stroke ``x_a``: ``Q = z_v = 0``,
    ``x_i = x_a + f/K_ac``, ``z_d = tau_d f / A_p`` (then ``z_d' = 0``).  The command current that
    holds it is ``i_c = k_fb x_a / k_tm``."""
    return np.array([x_a + f / params.K_ac, params.tau_d * f / params.A_p, 0.0, 0.0])


def zero_command(t: float) -> float:
    return 0.0


CommandFunction = Callable[[float], float]
