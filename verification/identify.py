"""Identification from simulated (or measured) vectoring tests: H1 transfer estimate and the notch.

* :func:`h1` — the H1 estimator ``H = S_uy / S_uu`` (``scipy.signal.csd`` / ``welch``, Hann
  windows, 50 % overlap) with the ordinary coherence ``|S_uy|^2 / (S_uu S_yy)``; H1 is unbiased for
  noise on the output only (Bendat & Piersol, *Random Data*, 4th ed., sec. 9.1).
* :func:`notch` — the apparent load-resonance notch of ``|x_a / i_c|``: the deepest local minimum
  in a band (coherent bins only), refined by a parabola in ``log|H|`` against ``f``, and its damping
  ratio from a least-squares fit of the second-order zero pair
  ``|H| ~ c r^s |1 - r^2 + 2 i zeta r|`` (``r = f / f_n``; ``f_n``, ``zeta``, ``c``, ``s`` fitted) over
  the bins within ±30 % of the parabola's minimum: sub-bin accuracy on short records.
* :func:`swept_sine_test` — one simulated Green-Run-like swept sine on one actuator (the command
  constructors of :mod:`multibody.commands`) and its H1 estimate.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import signal
from scipy.optimize import least_squares

from masv.validation import ValidationError, positive


@dataclass(frozen=True)
class Estimate:
    """An H1 estimate: frequency (Hz), complex ``H``, coherence."""

    freq_hz: np.ndarray
    H: np.ndarray
    coherence: np.ndarray


def h1(u, y, fs: float, nperseg: int, window: str = "hann", noverlap: int | None = None) -> Estimate:
    """H1 estimate of ``y/u`` sampled at ``fs`` Hz, segments of ``nperseg`` samples (module docstring).

    For a periodic excitation (repeated sweeps) pass ``nperseg`` = one period, ``window="boxcar"``,
    ``noverlap=0``: no leakage, and the coherence measures what is not the periodic linear part."""
    u = np.asarray(u, float)
    y = np.asarray(y, float)
    if u.shape != y.shape or u.ndim != 1:
        raise ValidationError("u/y", "expected two 1-D records of equal length")
    if not (16 <= nperseg <= u.size):
        raise ValidationError("nperseg", f"expected 16 <= nperseg <= record length {u.size}, got {nperseg}")
    fs = positive("fs", fs)
    kw = dict(fs=fs, window=window, nperseg=nperseg, noverlap=nperseg // 2 if noverlap is None else noverlap,
              detrend="constant")
    f, Suy = signal.csd(u, y, **kw)
    _, Suu = signal.welch(u, **kw)
    _, Syy = signal.welch(y, **kw)
    with np.errstate(divide="ignore", invalid="ignore"):
        H = Suy / Suu
        coh = np.abs(Suy) ** 2 / (Suu * Syy)
    return Estimate(f, H, np.nan_to_num(coh))


@dataclass(frozen=True)
class Notch:
    freq_hz: float
    zeta: float
    depth_db: float


def notch(est: Estimate, band_hz, min_coherence: float = 0.9) -> Notch:
    """The deepest notch of ``|H|`` in ``band_hz`` among bins with coherence >= ``min_coherence``."""
    f, H, c = est.freq_hz, est.H, est.coherence
    sel = np.flatnonzero((f >= band_hz[0]) & (f <= band_hz[1]) & (c >= min_coherence) & np.isfinite(H))
    if sel.size < 5:
        raise ValidationError("band_hz", f"fewer than 5 coherent bins in {band_hz} Hz")
    g = np.log(np.abs(H[sel]))
    i = int(np.argmin(g))
    if i in (0, sel.size - 1):
        raise ValidationError("band_hz", f"no interior minimum of |H| in {band_hz} Hz (minimum at the band edge)")
    fi = f[sel]
    # parabola through the three bins around the minimum
    p = np.polyfit(fi[i - 1:i + 2], g[i - 1:i + 2], 2)
    fn = float(-p[1] / (2 * p[0])) if p[0] > 0 else float(fi[i])
    win = (fi > 0.7 * fn) & (fi < 1.3 * fn)

    def resid(x):
        fz, z, lc, sl = x
        r = fi[win] / fz
        # zero pair over a local linear trend in log|H| (the poles' skirt); f_n free: sub-bin accuracy
        return g[win] - (lc + sl * np.log(r) + np.log(np.abs(1 - r ** 2 + 2j * z * r)))

    sol = least_squares(resid, [fn, 0.05, float(g[i]) - np.log(0.1), 0.0],
                        bounds=([0.8 * fn, 1e-4, -np.inf, -np.inf], [1.2 * fn, 1.0, np.inf, np.inf]))
    fn = float(sol.x[0])
    sol.x = sol.x[1:]
    depth = 20 / np.log(10) * float(max(g[:i].max(), g[i + 1:].max()) - g[i])
    return Notch(fn, float(sol.x[0]), depth)


def swept_sine_test(model, actuator: str, amplitude: float, f0_hz: float, f1_hz: float, duration: float,
                    h: float, repeats: int = 3, settle: float = 0.1, discard: int = 1):
    """Simulate ``repeats`` back-to-back logarithmic swept sines of ``amplitude`` A, ``f0 -> f1`` Hz
    in ``duration`` s each, on ``actuator`` (zero elsewhere), after ``settle`` s at rest; the first
    ``discard`` sweeps are the transient.  Returns ``(Estimate of x_a/i_c, SimulationResult)`` with
    one segment per remaining sweep (boxcar, no overlap: the excitation is periodic)."""
    from multibody import commands
    from multibody.simulate import simulate

    if not (isinstance(repeats, int) and 0 <= discard < repeats):
        raise ValidationError("repeats", f"expected an integer > discard = {discard}, got {repeats!r}")
    sweeps = [commands.chirp(amplitude, f0_hz, f1_hz, duration, t0=settle + k * duration) for k in range(repeats)]

    def cmd(t):
        k = min(int((t - settle) // duration), repeats - 1) if t >= settle else 0
        return sweeps[k](t)

    r = simulate(model, {actuator: cmd}, settle + repeats * duration, h)
    t = r.time
    keep = t >= settle + discard * duration - 0.5 * h
    u = np.array([cmd(ti) for ti in t[keep]])
    y = r.x_a[actuator][keep]
    n = int(round(duration / h))
    m = (u.size // n) * n
    return h1(u[:m], y[:m], 1.0 / h, n, window="boxcar", noverlap=0), r


def linear_notch_hz(ss, actuator: str, band_hz=(1.0, 40.0), n: int = 1500) -> float:
    """Notch of ``|x_a / i_c|`` of ``actuator`` in a named linear state space (the Exudyn
    linearisation, :func:`verification.formulations.linearise`), refined by golden-section search."""
    from scipy.optimize import minimize_scalar

    from masv import signals as sig
    from masv.frequency import balanced_frequency_response

    i = list(ss.input_labels).index(sig.command(actuator))
    o = list(ss.output_labels).index(sig.actuator_signal("x_a", actuator))
    A, B, C, D = (np.asarray(m) for m in (ss.A, ss.B, ss.C, ss.D))
    B, C, D = B[:, [i]], C[[o]], D[[o]][:, [i]]

    def mag(f):
        return float(np.abs(balanced_frequency_response(A, B, C, D, np.atleast_1d(f))).ravel()[0])

    f = np.geomspace(band_hz[0], band_hz[1], n)
    g = np.abs(balanced_frequency_response(A, B, C, D, f)).reshape(f.size, -1)[:, 0]
    k = int(np.argmin(g))
    if k in (0, f.size - 1):
        raise ValidationError("band_hz", f"no interior minimum of |x_a/i_c| in {band_hz} Hz")
    return float(minimize_scalar(mag, bounds=(f[k - 1], f[k + 1]), method="bounded",
                                 options={"xatol": 1e-9 * f[k]}).x)
