"""Adaptive frequency grids for Bode and Nichols plots: resolve lightly damped peaks and notches.

A uniform logarithmic grid steps over a resonance of half-power width ``2 zeta f_n`` unless its
spacing is finer than that everywhere.  :func:`adaptive_response` starts from a coarse logarithmic
grid and bisects (geometric midpoint) every interval across which the log-magnitude changes by more
than ``max_db`` or the phase by more than ``max_deg``, until no interval does or ``max_points`` is
reached.  Near a peak of damping ``zeta`` the phase turns by 180 deg over ``~2 zeta f_n``, so the
refinement concentrates there and the peak height is resolved to a fraction of ``max_db``.
"""
from __future__ import annotations

import numpy as np

from .validation import ValidationError

#: Default refinement thresholds between neighbouring points: magnitude (dB) and phase (deg).
MAX_DB = 0.5
MAX_DEG = 5.0


def adaptive_response(response, f_min_hz: float, f_max_hz: float, n_start: int = 200, *, max_db: float = MAX_DB,
                      max_deg: float = MAX_DEG, max_points: int = 20000, min_ratio: float = 1e-9):
    """Frequencies (Hz, ascending) and the response on an adaptively refined grid.

    Parameters
    ----------
    response : callable(freqs_hz) -> ndarray, complex, shape (n,) or (n, ...)
        Evaluated on arrays of frequencies; every trailing channel is refined together.
    f_min_hz, f_max_hz : float
        Band, Hz (0 < f_min < f_max).
    n_start : int
        Points of the starting logarithmic grid.
    max_db, max_deg : float
        Largest log-magnitude (dB) and phase (deg) change allowed between neighbours.
    max_points : int
        Stop refining at this many points.
    min_ratio : float
        Intervals narrower than this fraction of their frequency are not split (an exact zero).

    Returns
    -------
    (freqs_hz, H)
    """
    if not 0 < f_min_hz < f_max_hz:
        raise ValidationError("band", f"expected 0 < f_min < f_max, got {f_min_hz}, {f_max_hz}")
    if n_start < 2:
        raise ValidationError("n_start", f"expected at least 2 points, got {n_start}")
    f = np.geomspace(f_min_hz, f_max_hz, n_start)
    H = np.asarray(response(f))
    while f.size < max_points:
        Hc = H.reshape(H.shape[0], -1)
        with np.errstate(divide="ignore"):
            lm = 20 * np.log10(np.abs(Hc))
        dm = np.abs(np.diff(lm, axis=0))
        dm[~np.isfinite(dm)] = np.inf
        dp = np.degrees(np.abs(np.angle(Hc[1:] * np.conj(Hc[:-1]))))
        split = np.any((dm > max_db) | (dp > max_deg), axis=1) & (np.diff(f) > min_ratio * f[1:])
        idx = np.flatnonzero(split)
        if idx.size == 0:
            break
        idx = idx[: max_points - f.size]
        f_new = np.sqrt(f[idx] * f[idx + 1])
        H_new = np.asarray(response(f_new))
        f = np.concatenate([f, f_new])
        H = np.concatenate([H, H_new])
        order = np.argsort(f)
        f, H = f[order], H[order]
    return f, H
