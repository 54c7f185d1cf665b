"""Gain and phase margins of a SISO loop from its frequency response (negative-feedback convention).

python-control's ``stability_margins`` is SISO and needs a system object; the MASV loop breaks are
evaluated by the structured frequency response, so the crossings are found here on a grid and
refined by root finding on the exact response:

* phase crossover: ``L(j w)`` crosses the negative real axis (``Im L = 0``, ``Re L < 0``); the gain
  margin there is ``-20 log10 |L|`` dB;
* gain crossover: ``|L(j w)| = 1``; the phase margin there is ``180 deg + arg L`` wrapped to (-180, 180].

The reported margins are the smallest over all crossings.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import brentq


@dataclass(frozen=True)
class Margins:
    """Margins of one loop. ``inf``/``nan`` where a crossing does not exist in the band."""

    gain_margin_db: float
    phase_crossover_hz: float
    phase_margin_deg: float
    gain_crossover_hz: float
    phase_crossings_hz: tuple
    gain_crossings_hz: tuple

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
    if gm:
        k = int(np.argmin(np.abs(gm)))
        gm_db, f_pc = gm[k], phase_x[k]
    else:
        gm_db, f_pc = np.inf, np.nan
    if pm:
        k = int(np.argmin(np.abs(pm)))
        pm_deg, f_gc = pm[k], gain_x[k]
    else:
        pm_deg, f_gc = np.inf, np.nan
    return Margins(float(gm_db), float(f_pc), float(pm_deg), float(f_gc), tuple(phase_x), tuple(gain_x))
