"""Gain and phase margins of a SISO loop from its frequency response (negative-feedback convention).

python-control's ``stability_margins`` is SISO and needs a system object; the MASV loop breaks are
evaluated by the structured frequency response, so the crossings are found here on a grid and
refined by root finding on the exact response:

* phase crossover ``k``: ``L(j w)`` crosses the negative real axis (``Im L = 0``, ``Re L < 0``);
  its signed gain margin is ``g_k = -20 log10 |L|`` dB (positive: the gain may rise by ``g_k``,
  negative: it may fall by ``|g_k|`` before that crossing reaches -1);
* gain crossover ``k``: ``|L(j w)| = 1``; its signed phase margin is ``p_k = 180 deg + arg L``
  wrapped to [-180, 180) (positive: phase lag may grow by ``p_k``; negative: the crossing lies
  in the upper half plane, ``|p_k|`` of phase LEAD from -1).

**The rule (deliberate, the same for both margins).**  A margin is the distance of the loop's
crossings from the critical point -1: the reported gain margin is ``min_k |g_k|`` (dB) and the
reported phase margin ``min_k |p_k|`` (deg), the smallest pure gain change (up or down) or pure
phase change (lag or lead) that puts some crossing on -1; with no crossing in the band it is
``inf``.  Both are therefore >= 0, continuous in the loop's parameters while the set of crossings
persists, and a tie between two crossings (equal distance) changes neither value: the reported
crossover frequency is then the lower one (ties within ``TIE_RTOL`` of the distance).

Why not the signed value of the nearest crossing (the previous rule): below about 6.6 Hz the
RS-25 loop has gain crossovers at ``p = +82`` and ``p = -83`` deg (the second one with arg L = +97 deg, past the pendulum resonance); the nearest one switched
between them as the load stiffness moved, so the sign flipped between neighbouring samples and a
near-tie decided the octave verdict's edge.  Whether the nominal loop is stable is not a margin's
business: the closed-loop eigenvalues decide it (``masv.metrics.ModelMetrics.stable``), and a
margin is read as the robustness of a stable loop.  The signed per-crossing values are kept
(``gain_margins_db``, ``phase_margins_deg``).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import brentq

#: Two crossings whose distances from -1 differ by less than this fraction are a tie: the lower
#: crossover frequency is reported (the margin's value is the same either way).
TIE_RTOL = 1e-9


@dataclass(frozen=True)
class Margins:
    """Margins of one loop. ``inf``/``nan`` where a crossing does not exist in the band."""

    gain_margin_db: float
    phase_crossover_hz: float
    phase_margin_deg: float
    gain_crossover_hz: float
    phase_crossings_hz: tuple
    gain_crossings_hz: tuple
    gain_margins_db: tuple = ()       # signed g_k at each phase crossover (module docstring)
    phase_margins_deg: tuple = ()     # signed p_k at each gain crossover

    def as_dict(self) -> dict:
        return {k: (list(v) if isinstance(v, tuple) else v) for k, v in self.__dict__.items()}


def loop_margins(evaluate, freqs_hz) -> Margins:
    """Margins of the loop ``L`` given ``evaluate(f_hz_array) -> complex array`` and a search grid (Hz)."""
    f = np.asarray(freqs_hz, float)
    L = np.asarray(evaluate(f))

    def scalar(fi):
        return complex(np.asarray(evaluate(np.array([fi])))[0])

    phase_x, gm = [], []
    im = L.imag
    for i in np.flatnonzero(np.sign(im[:-1]) * np.sign(im[1:]) < 0):
        if L.real[i] >= 0 and L.real[i + 1] >= 0:
            continue
        fx = brentq(lambda x: scalar(x).imag, f[i], f[i + 1], xtol=1e-12 * f[i], rtol=1e-13)
        Lx = scalar(fx)
        if Lx.real < 0:
            phase_x.append(fx)
            gm.append(-20 * np.log10(abs(Lx)))
    gain_x, pm = [], []
    mag = np.abs(L) - 1.0
    for i in np.flatnonzero(np.sign(mag[:-1]) * np.sign(mag[1:]) < 0):
        fx = brentq(lambda x: abs(scalar(x)) - 1.0, f[i], f[i + 1], xtol=1e-12 * f[i], rtol=1e-13)
        gain_x.append(fx)
        ph = np.degrees(np.angle(scalar(fx)))
        pm.append((ph + 180.0 + 180.0) % 360.0 - 180.0)
    gm_db, f_pc = _nearest(gm, phase_x)
    pm_deg, f_gc = _nearest(pm, gain_x)
    return Margins(float(gm_db), float(f_pc), float(pm_deg), float(f_gc), tuple(phase_x), tuple(gain_x),
                   tuple(float(g) for g in gm), tuple(float(p) for p in pm))


def _nearest(signed, freqs) -> tuple:
    """``(min_k |signed_k|, its frequency)``; ties (:data:`TIE_RTOL`) go to the lowest frequency,
    ``(inf, nan)`` without crossings."""
    if not signed:
        return np.inf, np.nan
    d = np.abs(np.asarray(signed, float))
    dmin = d.min()
    ties = np.flatnonzero(d <= dmin * (1.0 + TIE_RTOL))
    k = min(ties, key=lambda i: freqs[i])
    return dmin, freqs[k]
