"""Describing functions: amplitude-dependent linear equivalents of the load-path nonlinearities (SPEC V12).

For a sinusoidal input ``x = A sin(w t)`` the describing function of a nonlinearity ``y(x, x')``
is the first Fourier harmonic of ``y`` divided by the input (Gelb & Vander Velde, *Multiple-Input
Describing Functions and Nonlinear System Design*, 1968, ch. 2; Slotine & Li, *Applied Nonlinear
Control*, 1991, sec. 5.2).  Closed forms used here:

* deadband (dead zone) of half width ``b`` and slope ``k``, ``A > b`` (Slotine & Li Eq. 5.17)::

      N(A) = k [1 - (2/pi) (asin(b/A) + (b/A) sqrt(1 - (b/A)^2))],    N = 0 for A <= b

* cubic spring ``k x + k3 x^3``: ``N(A) = k + (3/4) k3 A^2``;
* Coulomb friction ``T_c sign(x')`` at rotation amplitude ``A``, frequency ``w``: the first
  harmonic is in phase with the velocity, equivalent viscous damping ``c_eq = 4 T_c / (pi A w)``;
  plus any viscous part ``c_v``;
* a spring ``K_b`` in series with ``K``: ``1/K_eq = 1/K + 1/K_b``;
* a Maxwell element, a damper ``c`` in series with a spring-damper ``Z_b = K_b (1 + i w beta) + i w D_b``
  (friction's equivalent damper on the gimbal block, behind the bearing): the impedance
  ``Z = Z_b Z_f / (Z_b + Z_f)``, ``Z_f = i w c``, i.e. an equivalent stiffness ``Re Z`` and damping
  ``Im Z / w``; with ``beta = D_b = 0``::

      K_eq = K_b (w c)^2 / (K_b^2 + (w c)^2),    c_eq = c K_b^2 / (K_b^2 + (w c)^2)

Limits (where describing functions are known to be poor, SPEC V12): near the deadband width
(``A`` within a few ``b``, the response has strong higher harmonics and the loop may jump), in
stick-slip (friction torque comparable with the driving torque: the engine sticks for part of the
cycle and the equivalent damping is not a viscous one), and for ``|k3| A^2`` comparable with
``k``.  :func:`numerical` evaluates the first harmonic of any law by quadrature, as an
independent check of the closed forms and for the regularised (tanh) friction law.
"""
from __future__ import annotations

import math
from typing import Callable

import numpy as np

from .validation import ValidationError, non_negative, positive


def deadband_gain(A: float, b: float, k: float = 1.0) -> float:
    """Describing function of a dead zone of half width ``b``, slope ``k``, at amplitude ``A`` (module docstring)."""
    A = non_negative("A", A)
    b = non_negative("b", b)
    if A <= b:
        return 0.0
    r = b / A
    return k * (1.0 - (2.0 / math.pi) * (math.asin(r) + r * math.sqrt(1.0 - r * r)))


def cubic_gain(A: float, k: float, k3: float) -> float:
    """Describing function ``k + 3/4 k3 A^2`` of ``k x + k3 x^3``."""
    return k + 0.75 * k3 * non_negative("A", A) ** 2


def coulomb_damping(torque: float, A: float, omega: float) -> float:
    """Equivalent viscous damping ``4 T_c / (pi A w)`` of Coulomb friction, N m s/rad."""
    return 4.0 * non_negative("torque", torque) / (math.pi * positive("A", A) * positive("omega", omega))


def series(K: float, K_b: float) -> float:
    """Stiffness of ``K`` in series with ``K_b``: ``1 / (1/K + 1/K_b)``."""
    return 1.0 / (1.0 / positive("K", K) + 1.0 / positive("K_b", K_b))


def maxwell(c: float, K_b: float, omega: float, beta: float = 0.0, D_b: float = 0.0) -> complex:
    """Impedance ``Z_b Z_f / (Z_b + Z_f)`` of a damper ``c`` in series with the bearing
    ``Z_b = K_b (1 + i w beta) + i w D_b`` at ``w`` rad/s (module docstring): ``Re`` N m/rad, ``Im / w`` N m s/rad."""
    c, omega = non_negative("c", c), positive("omega", omega)
    Z_b = positive("K_b", K_b) * (1 + 1j * omega * non_negative("beta", beta)) + 1j * omega * non_negative("D_b", D_b)
    Z_f = 1j * omega * c
    return complex(Z_b * Z_f / (Z_b + Z_f)) if c > 0 else 0j


def numerical(law: Callable[[float, float], float], A: float, omega: float = 1.0, n: int = 4096) -> complex:
    """First harmonic of ``law(x, x')`` for ``x = A sin(w t)`` divided by ``A``: ``N = N_p + i N_q``.

    ``N_p`` is the equivalent stiffness, ``N_q / w`` the equivalent viscous damping (midpoint rule
    on ``n`` points per period: spectrally accurate for smooth laws, O(1/n^2) for kinks)."""
    A = positive("A", A)
    if n < 16:
        raise ValidationError("n", "expected at least 16 points per period")
    phi = (np.arange(n) + 0.5) * 2 * np.pi / n
    x = A * np.sin(phi)
    v = A * omega * np.cos(phi)
    y = np.array([law(xi, vi) for xi, vi in zip(x, v)])
    return complex(2.0 * np.mean(y * np.sin(phi)) / A, 2.0 * np.mean(y * np.cos(phi)) / A)
