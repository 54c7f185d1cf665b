"""MASV at a given amplitude: the describing-function equivalents inserted into the linear model (V12).

At a vectoring test's response amplitudes (gimbal rotation amplitude ``theta`` rad, load-path
deflection amplitude ``d`` m, frequency ``w``), each nonlinear option of
:class:`fem_models.hardware.nonlinear.Nonlinear` becomes a linear element (:mod:`masv.describing`):

* friction -> an equivalent gimbal damping ``D_n = (4 T_c / (pi theta w) + c_v) (a1 a1^T + a2 a2^T)``
  added to each engine's ``D_n`` (the regularised law's first harmonic, :func:`masv.describing.numerical`,
  when ``theta w`` is not large against the velocity scale);
* deadband and load spring -> an equivalent actuator stiffness ``K_ac N(d)`` (the first harmonic
  of the composite law, closed forms in :mod:`masv.describing`);
* bearing -> its stiffness in series with the actuator's: ``1/K_eq = 1/K_ac + r^2 / K_b`` with
  ``r`` the actuator's moment arm about its gimbal axis (quasi-static: the gimbal block's inertia
  is neglected, which holds while the block's own frequency ``sqrt(K_b / J_block)`` is far above
  the notch).

Then the MASV notch of ``|x_a / i_c|`` (:func:`masv.analysis.piston_antiresonance_hz`) is the
describing-function prediction of the apparent load resonance at that amplitude.
"""
from __future__ import annotations

import dataclasses
import math

import numpy as np

from fem_models.hardware import gimbal_torque_arm
from masv import describing
from masv.analysis import piston_antiresonance_hz

from .formulations import build_masv_model


def equivalent_stiffness(hardware, actuator, d: float) -> float:
    """Equivalent load-path stiffness of ``actuator`` at deflection amplitude ``d`` (module docstring), N/m."""
    nl = hardware.nonlinear
    K = actuator.params.K_ac
    if nl.deadband is not None or nl.load_spring is not None:
        from multibody.nonlinear import load_path_force   # the law the Exudyn model uses
        if d <= 0:
            K_eq = 0.0 if nl.deadband is not None else K
        elif nl.load_spring is None:
            K_eq = describing.deadband_gain(d, nl.deadband.half_width, K)
        elif nl.deadband is None:
            K_eq = describing.cubic_gain(d, K, nl.load_spring.cubic)
        else:
            K_eq = describing.numerical(lambda x, v: load_path_force(K, x, nl), d).real
        K = K_eq
    if nl.bearing is not None:
        arm = float(np.linalg.norm(gimbal_torque_arm(hardware.engine(actuator.engine), actuator)))
        K = 0.0 if K <= 0 else 1.0 / (1.0 / K + arm ** 2 / nl.bearing.stiffness)
    return K


def equivalent_damping(hardware, theta: float, omega: float) -> float:
    """Equivalent gimbal damping of the friction at rotation amplitude ``theta``, rate ``omega``, N m s/rad."""
    fr = hardware.nonlinear.friction
    if fr is None:
        return 0.0
    if theta * omega > 20 * fr.velocity_scale:
        return describing.coulomb_damping(fr.coulomb_torque, theta, omega) + fr.viscous
    law = lambda x, v: fr.coulomb_torque * math.tanh(v / fr.velocity_scale) + fr.viscous * v  # noqa: E731
    return describing.numerical(law, theta, omega).imag / omega


def equivalent_model(modal, hardware, settings, theta: float, d: float, omega: float):
    """The MASV model with every nonlinear option replaced by its equivalent at these amplitudes."""
    c = equivalent_damping(hardware, theta, omega)
    if c > 0:
        engines = []
        for e in modal.engines:
            a = np.asarray(e.axes)
            engines.append(dataclasses.replace(e, D_n=e.D_n + c * (a @ a.T)))
        modal = dataclasses.replace(modal, engines=tuple(engines))
    acts = tuple(dataclasses.replace(a, params=dataclasses.replace(a.params, K_ac=equivalent_stiffness(hardware, a, d)))
                 for a in hardware.actuators)
    return build_masv_model(modal, dataclasses.replace(hardware, actuators=acts), settings)


def predicted_notch_hz(modal, hardware, settings, actuator: str, theta: float, d: float, omega: float,
                       band_hz=(1.0, 40.0)) -> float:
    """Describing-function prediction of the apparent load-resonance notch of ``actuator``, Hz."""
    return piston_antiresonance_hz(equivalent_model(modal, hardware, settings, theta, d, omega), actuator,
                                   band_hz=band_hz)
