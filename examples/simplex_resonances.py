"""The simplex model: pendulum mode and load resonance of one actuator on a rigid engine.

One hydraulic servoactuator drives a rigid engine (inertia ``J_n`` about the gimbal, kg m^2) at the
moment arm ``R`` (m) through the load spring ``K_L`` (backup structure, N/m), in series with the
actuator's own stiffness ``K_ac`` (oil column and body, N/m): ``K_T = (1/K_L + 1/K_ac)^-1`` (paper
Eq. 1).  With a gimbal stiffness ``K_n`` (N m/rad) the two characteristic frequencies are

    pendulum mode     omega_p = sqrt((K_T R^2 + K_n) / J_n)     rad/s   (paper Eq. 9)
    load resonance    omega_L = sqrt((K_L R^2 + K_n) / J_n)     rad/s   (paper Eq. 10)

``omega_p`` is the engine swinging on the actuator held at a fixed length; ``omega_L`` is the engine
on the load spring alone.  In closed loop the piston stroke ``x_a`` per valve command ``i_c`` (m/A)
has an antiresonance (notch) at ``omega_L``: it is a zero of ``x_a/i_c``, the frequency at which
the engine's inertia and the load spring cancel, whatever the servo does.  That is how a test
identifies ``K_L``.

This script builds the state-space simplex model of the reference RS-25 actuator (paper Eqs.
15-23, :func:`masv.simplex.simplex_model`), prints both closed forms, and finds the notch of
``x_a/i_c`` twice: as the transmission zero of the state-space model and as the minimum of the
computed frequency response.

Run: ``python examples/simplex_resonances.py``
"""
from __future__ import annotations

import math

import numpy as np

from masv.analysis import transmission_zeros
from masv.params import rs25_reference
from masv.simplex import load_resonance_frequency_hz, pendulum_frequency_hz, simplex_matrices, simplex_model


def notch_from_zeros_hz(actuator, load) -> float:
    """The undamped zero pair of ``x_a/i_c`` (Hz): the imaginary transmission zero of (A, b, c_x_a)."""
    A, b, C = simplex_matrices(actuator, load)
    zeros = transmission_zeros(A, b, C[1:2])
    oscillatory = zeros[np.abs(zeros.imag) > 1e-6 * np.abs(zeros).max()]
    return float(np.abs(oscillatory[0]) / (2 * math.pi))


def notch_from_response_hz(actuator, load, f_min=2.0, f_max=30.0, n=20001) -> float:
    """The frequency of the deepest point of ``|x_a/i_c|`` on a fine grid (Hz)."""
    sys = simplex_model(actuator, load)
    f = np.linspace(f_min, f_max, n)
    H = sys.frequency_response(2 * math.pi * f).frdata[1, 0]     # output x_a, input i_c
    return float(f[np.argmin(np.abs(H))])


def main() -> dict:
    actuator, load = rs25_reference()
    result = {
        "pendulum_hz": pendulum_frequency_hz(actuator, load),
        "load_resonance_hz": load_resonance_frequency_hz(load),
        "notch_zero_hz": notch_from_zeros_hz(actuator, load),
        "notch_response_hz": notch_from_response_hz(actuator, load),
    }
    print(f"reference RS-25 actuator: J_n = {load.J_n:g} kg m^2, R = {load.R:g} m, K_L = {load.K_L:.3g} N/m, "
          f"K_ac = {actuator.K_ac:.3g} N/m")
    print(f"pendulum mode, Eq. 9:              {result['pendulum_hz']:.4f} Hz")
    print(f"load resonance, Eq. 10:            {result['load_resonance_hz']:.4f} Hz")
    print(f"x_a/i_c notch, transmission zero:  {result['notch_zero_hz']:.4f} Hz")
    print(f"x_a/i_c notch, deepest response:   {result['notch_response_hz']:.4f} Hz")
    return result


if __name__ == "__main__":
    main()
