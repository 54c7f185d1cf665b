"""MASV at a given amplitude: the describing-function equivalents inserted into the linear model (V12).

At a vectoring test's response amplitudes (gimbal rotation amplitude ``theta`` rad, load-path
deflection amplitude ``d`` m, frequency ``w``), each nonlinear option of
:class:`fem_models.hardware.nonlinear.Nonlinear` becomes a linear element (:mod:`masv.describing`):

* friction -> an equivalent gimbal damping ``D_n = (4 T_c / (pi theta w) + c_v) (a1 a1^T + a2 a2^T)``
  added to each engine's ``D_n`` (the regularised law's first harmonic, :func:`masv.describing.numerical`,
  when ``theta w`` is not large against the velocity scale);
* deadband and load spring -> an equivalent actuator stiffness ``K_ac N(d)`` (the first harmonic
  of the composite law, closed forms in :mod:`masv.describing`);
* bearing (a linear element, no amplitude) -> a residual stroke flexibility added to MASV's exact
  residual ``R_res`` (:func:`with_bearing`): the bearing sits between the gimbal block, which
  carries the actuators, and the engine, so an actuator force ``F_k`` turns the block against the
  engine by ``K_b^-1 (arm_k F_k)`` and strokes actuator ``j`` by ``arm_j . K_b^-1 arm_k F_k``:
  ``R_res += A^T A / K_b`` with ``A`` the (2 x m) gimbal-axis torque arms of one engine's actuators.
  It is in series with the structure's load stiffness: in the notch, ``1/K = 1/(K_L r^2) + 1/K_b``
  (quasi-static: the gimbal block's inertia is neglected, which holds while the block's own
  frequency is far above the notch).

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


def equivalent_stiffness(hardware, actuator, d: float, bias: float = 0.0) -> float:
    """Equivalent load-path stiffness of ``actuator`` at deflection amplitude ``d`` about a static
    deflection ``bias`` (the gravity/thrust preload: a preloaded deadband is not crossed while
    ``|bias| > b + d``), N/m.  Closed forms without bias, the first harmonic of the law by
    quadrature with one (the dual-input describing function)."""
    nl = hardware.nonlinear
    K = actuator.params.K_ac
    if nl.deadband is None and nl.load_spring is None:
        return K
    from multibody.nonlinear import load_path_force   # the law the Exudyn model uses
    if d <= 0:
        return 0.0 if (nl.deadband is not None and abs(bias) <= nl.deadband.half_width) else K
    if bias == 0.0 and nl.load_spring is None:
        return describing.deadband_gain(d, nl.deadband.half_width, K)
    if bias == 0.0 and nl.deadband is None:
        return describing.cubic_gain(d, K, nl.load_spring.cubic)
    return describing.numerical(lambda x, v: load_path_force(K, bias + x, nl), d).real


def with_bearing(modal, hardware, K_b: float):
    """``modal`` with the bearing's stroke flexibility ``A^T A / K_b`` added to ``R_res`` (module docstring)."""
    m = len(modal.actuator_names)
    R = np.zeros((m, m)) if modal.R_res is None else np.array(modal.R_res, float)
    for e in hardware.engines:
        idx = [j for j, n in enumerate(modal.actuator_names) if modal.actuator_engine[j] == e.name]
        acts = {a.name: a for a in hardware.actuators}
        A = np.column_stack([gimbal_torque_arm(e, acts[modal.actuator_names[j]]) for j in idx])   # (2, k)
        R[np.ix_(idx, idx)] += A.T @ A / K_b
    return dataclasses.replace(modal, R_res=R)


def equivalent_damping(hardware, theta: float, omega: float) -> float:
    """Equivalent gimbal damping of the friction at rotation amplitude ``theta``, rate ``omega``, N m s/rad."""
    fr = hardware.nonlinear.friction
    if fr is None:
        return 0.0
    if theta * omega > 20 * fr.velocity_scale:
        return describing.coulomb_damping(fr.coulomb_torque, theta, omega) + fr.viscous
    law = lambda x, v: fr.coulomb_torque * math.tanh(v / fr.velocity_scale) + fr.viscous * v  # noqa: E731
    return describing.numerical(law, theta, omega).imag / omega


def equivalent_model(modal, hardware, settings, theta: float, d: float, omega: float, bias: dict | None = None):
    """The MASV model with every nonlinear option replaced by its equivalent at these amplitudes
    (``bias``: static load-path deflection per actuator name, m; default 0)."""
    if hardware.nonlinear.bearing is not None:
        modal = with_bearing(modal, hardware, hardware.nonlinear.bearing.stiffness)
    c = equivalent_damping(hardware, theta, omega)
    if c > 0:
        engines = []
        for e in modal.engines:
            a = np.asarray(e.axes)
            engines.append(dataclasses.replace(e, D_n=e.D_n + c * (a @ a.T)))
        modal = dataclasses.replace(modal, engines=tuple(engines))
    acts = tuple(dataclasses.replace(a, params=dataclasses.replace(a.params, K_ac=equivalent_stiffness(hardware, a, d, (bias or {}).get(a.name, 0.0))))
                 for a in hardware.actuators)
    return build_masv_model(modal, dataclasses.replace(hardware, actuators=acts), settings)


def predicted_notch_hz(modal, hardware, settings, actuator: str, theta: float, d: float, omega: float,
                       band_hz=(1.0, 40.0), bias: dict | None = None) -> float:
    """Describing-function prediction of the apparent load-resonance notch of ``actuator``, Hz."""
    return piston_antiresonance_hz(equivalent_model(modal, hardware, settings, theta, d, omega, bias), actuator,
                                   band_hz=band_hz)


def predicted_dwell_response(modal, hardware, settings, actuator: str, freqs_hz, theta, d,
                             bias: dict | None = None) -> np.ndarray:
    """Describing-function prediction of a stepped-sine test: at each dwell frequency ``f_k`` the
    MASV ``x_a / i_c`` of ``actuator`` with the equivalent elements at that dwell's own response
    amplitudes ``theta_k`` (rad) and ``d_k`` (m), complex.  A first-harmonic balance point by point:
    what the describing functions claim a steady-state dwell measures."""
    from masv import signals
    from masv.frequency import frequency_response

    out = np.empty(len(freqs_hz), complex)
    for k, (fk, th, dk) in enumerate(zip(freqs_hz, theta, d)):
        m = equivalent_model(modal, hardware, settings, float(th), float(dk), 2 * math.pi * float(fk), bias)
        out[k] = frequency_response(m, np.atleast_1d(float(fk)), [signals.command(actuator)],
                                    [signals.actuator_signal("x_a", actuator)])[0, 0, 0]
    return out
