"""Command currents for :func:`multibody.simulate.simulate`: step, sine and chirp per actuator.

Each constructor returns a callable ``i_c(t)`` (A, ``t`` in s) that is zero before its start time
``t0``.  ``simulate`` takes ``{actuator: callable}``.  With the reference actuator (``k_tm = 5``,
``k_fb = 0.5``, DC gain 10 m/A) 1e-4 A commands 1 mm of stroke.

* ``step(A, t0)``: ``A`` for ``t >= t0``.
* ``sine(A, f, t0, phase)``: ``A sin(2 pi f (t - t0) + phase)`` for ``t >= t0``.
* ``chirp(A, f0, f1, duration, t0, method)``: a swept sine from ``f0`` to ``f1`` Hz over
  ``duration`` s (zero after it). ``method = "logarithmic"`` (default, equal time per octave,
  instantaneous frequency ``f0 (f1/f0)^(tau/T)``) or ``"linear"`` (``f0 + (f1 - f0) tau / T``).  The
  phase is the integral of the instantaneous frequency, so the sweep is continuous.
"""
from __future__ import annotations

import math
from typing import Callable

from masv.validation import ValidationError, finite, non_negative, positive


def step(amplitude: float, t0: float = 0.0) -> Callable[[float], float]:
    """Step of ``amplitude`` A at ``t0`` s."""
    a = finite("amplitude", amplitude)
    t0 = non_negative("t0", t0)
    return lambda t: a if t >= t0 else 0.0


def sine(amplitude: float, frequency_hz: float, t0: float = 0.0, phase: float = 0.0) -> Callable[[float], float]:
    """``amplitude sin(2 pi f (t - t0) + phase)`` A from ``t0`` s (phase in rad)."""
    a = finite("amplitude", amplitude)
    w = 2 * math.pi * positive("frequency_hz", frequency_hz)
    t0 = non_negative("t0", t0)
    ph = finite("phase", phase)
    return lambda t: a * math.sin(w * (t - t0) + ph) if t >= t0 else 0.0


def chirp(amplitude: float, f0_hz: float, f1_hz: float, duration: float, t0: float = 0.0,
          method: str = "logarithmic") -> Callable[[float], float]:
    """Swept sine ``f0_hz -> f1_hz`` over ``duration`` s from ``t0`` s (zero outside the sweep)."""
    a = finite("amplitude", amplitude)
    f0 = positive("f0_hz", f0_hz)
    f1 = positive("f1_hz", f1_hz)
    T = positive("duration", duration)
    t0 = non_negative("t0", t0)
    if method == "linear":
        def phase(tau):
            return 2 * math.pi * (f0 * tau + 0.5 * (f1 - f0) * tau * tau / T)
    elif method == "logarithmic":
        if f1 == f0:
            def phase(tau):
                return 2 * math.pi * f0 * tau
        else:
            k = math.log(f1 / f0) / T

            def phase(tau):
                return 2 * math.pi * f0 * math.expm1(k * tau) / k
    else:
        raise ValidationError("method", f"expected 'logarithmic' or 'linear', got {method!r}")
    return lambda t: a * math.sin(phase(t - t0)) if t0 <= t <= t0 + T else 0.0
