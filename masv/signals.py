"""Signal names shared by MASV and the multibody linearisation, so their systems line up by name.

Inputs:  ``i_c[<actuator>]`` (A), ``tau_x|tau_y|tau_z[<engine>]`` (N m, external torque on the engine).
Outputs: ``x_a[<actuator>]`` stroke (m), ``f[<actuator>]`` force (N), ``dP[<actuator>]`` differential
pressure ``f/A_p`` (Pa), ``x_i[<actuator>]`` ideal piston position (m), ``beta_x|beta_y|beta_z[<engine>]``
relative engine rotation (rad, global axes) and ``beta_pitch|beta_yaw[<engine>]`` its gimbal-axis components.
(python-control forbids '.' in signal names, so names of actuators and engines must not contain one.)
States: ``x_i|z_d|Q|z_v[<actuator>]`` and ``eta[k]``, ``eta_dot[k]`` (k from 0); with damped
(Kelvin-Voigt) static modes (``masv.model``) also ``eta[k]`` of each static mode (first order, no rate)
and the residual's filtered forces ``f_res[<actuator>]``, after the hydraulic states.
"""
from __future__ import annotations

ACTUATOR_STATES = ("x_i", "z_d", "Q", "z_v")
ACTUATOR_OUTPUTS = ("x_a", "f", "dP", "x_i")
AXES = ("x", "y", "z")
GIMBAL_AXES = ("pitch", "yaw")


def command(actuator: str) -> str:
    return f"i_c[{actuator}]"


def torque(engine: str, axis: str) -> str:
    return f"tau_{axis}[{engine}]"


def actuator_signal(quantity: str, actuator: str) -> str:
    return f"{quantity}[{actuator}]"


def beta(engine: str, component: str) -> str:
    """``component`` is one of x, y, z (global) or pitch, yaw (gimbal axes)."""
    return f"beta_{component}[{engine}]"


def modal_state(k: int, rate: bool = False) -> str:
    return f"eta_dot[{k}]" if rate else f"eta[{k}]"


def output_names(actuators, engines) -> list[str]:
    """All outputs in SPEC 4.2 order: per quantity over actuators, then beta per engine."""
    names = [actuator_signal(q, a) for q in ACTUATOR_OUTPUTS for a in actuators]
    for e in engines:
        names += [beta(e, c) for c in AXES + GIMBAL_AXES]
    return names


def input_names(actuators, engines, torques: bool = True) -> list[str]:
    names = [command(a) for a in actuators]
    if torques:
        names += [torque(e, c) for e in engines for c in AXES]
    return names
