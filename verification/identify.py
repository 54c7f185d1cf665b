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

import math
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


# -- stepped-sine dwells: the first harmonic at steady state (what a describing function predicts) --

@dataclass(frozen=True)
class Dwell:
    """A stepped-sine test: per dwell frequency (Hz) the steady-state first harmonic ``H`` of
    ``x_a / i_c``, the first-harmonic amplitudes of the gimbal rotation ``theta`` (rad) and of the
    load-path deflection (m), and two quality measures: ``distortion`` (RMS of ``x_a`` beyond its
    first harmonic, relative to it) and ``drift`` (``|H_1 - H_2| / |H|`` between the two halves of
    the measured cycles: what is left of the transient).

    ``H_load`` is the first harmonic of ``x_a / f`` (the actuator force): the structure and engine
    as the actuator sees them.  That part is linear whatever the actuator's own law (deadband,
    cubic spring), so its zero is the linear load's: ``X_a1 = Y(w) F_1`` exactly.  An actuator-side
    element moves the apparent notch of ``x_a / i_c`` only through ``F_1 / I_1`` (and through the
    other actuators' forces); friction and the bearing act on the load and move ``H_load``'s too."""

    freq_hz: np.ndarray
    H: np.ndarray
    theta: np.ndarray
    deflection: np.ndarray
    distortion: np.ndarray
    drift: np.ndarray
    H_load: np.ndarray | None = None


def first_harmonic(t, y, f_hz: float) -> tuple[complex, float]:
    """Least-squares fit ``y ~ a + b t + Re(Y e^{i w t})`` over the samples: ``(Y, residual RMS)``
    (the trend absorbs a slow drift of the mean; exact for a record of whole periods)."""
    t = np.asarray(t, float)
    y = np.asarray(y, float)
    w = 2 * np.pi * f_hz
    tc = t - t.mean()
    M = np.column_stack([np.ones_like(t), tc, np.cos(w * t), np.sin(w * t)])
    c, *_ = np.linalg.lstsq(M, y, rcond=None)
    r = y - M @ c
    return complex(c[2], -c[3]), float(np.sqrt(np.mean(r * r)))


def dwell_test(model, actuator: str, engine: str, amplitude: float, freqs_hz, h: float,
               settle_cycles: int = 6, measure_cycles: int = 4, first_settle_cycles: int = 10,
               progress=None) -> Dwell:
    """One simulation of back-to-back sine dwells ``amplitude cos(2 pi f_k (t - t_k))`` A on
    ``actuator`` (zero elsewhere): ``settle_cycles`` then ``measure_cycles`` whole periods at each
    ``f_k`` (``first_settle_cycles`` for the first, which starts from rest).  Each dwell starts at
    the command's peak, where the servo-valve's integrated flow crosses zero, so the piston's mean
    position does not jump between dwells.  The first harmonics are taken over the measured cycles
    (:func:`first_harmonic`)."""
    from multibody.simulate import simulate

    f = np.asarray(freqs_hz, float)
    if f.ndim != 1 or f.size < 5 or not np.all(f > 0):
        raise ValidationError("freqs_hz", "expected at least 5 positive dwell frequencies")
    if not (isinstance(settle_cycles, int) and isinstance(measure_cycles, int) and measure_cycles >= 2
            and settle_cycles >= 1 and first_settle_cycles >= settle_cycles):
        raise ValidationError("cycles", "expected integers settle >= 1, measure >= 2, first settle >= settle")
    n_cyc = np.array([first_settle_cycles + measure_cycles] + [settle_cycles + measure_cycles] * (f.size - 1))
    t_start = np.concatenate([[0.0], np.cumsum(n_cyc / f)])
    if h > 0.05 / f.max():
        raise ValidationError("h", f"expected at least 20 steps per period of {f.max():.3g} Hz, got h = {h}")

    def cmd(t):
        k = min(int(np.searchsorted(t_start, t, side="right")) - 1, f.size - 1)
        return amplitude * math.cos(2 * math.pi * f[k] * (t - t_start[k]))

    sim = simulate(model, {actuator: cmd}, float(t_start[-1]), h, progress=progress)
    t = np.asarray(sim.time)
    xa = np.asarray(sim.x_a[actuator])
    dfl = np.asarray(sim.x_i[actuator]) - xa
    force = np.asarray(sim.f[actuator])
    beta = np.asarray(sim.beta_pitch[engine])
    H, th, dd, dist, drift = (np.empty(f.size, complex), *(np.empty(f.size) for _ in range(4)))
    H_load = np.empty(f.size, complex)
    for k, fk in enumerate(f):
        t1 = t_start[k + 1]
        t0 = t1 - measure_cycles / fk
        w = (t >= t0 - 0.5 * h) & (t <= t1 + 0.5 * h)
        u = np.array([amplitude * math.cos(2 * math.pi * fk * (ti - t_start[k])) for ti in t[w]])
        U, _ = first_harmonic(t[w], u, fk)
        Y, ry = first_harmonic(t[w], xa[w], fk)
        H[k] = Y / U
        H_load[k] = Y / first_harmonic(t[w], force[w], fk)[0]
        th[k] = abs(first_harmonic(t[w], beta[w], fk)[0])
        dd[k] = abs(first_harmonic(t[w], dfl[w], fk)[0])
        dist[k] = ry / (abs(Y) / math.sqrt(2))
        half = t[w] < 0.5 * (t0 + t1)
        Hh = [first_harmonic(t[w][s], xa[w][s], fk)[0] / first_harmonic(t[w][s], u[s], fk)[0]
              for s in (half, ~half)]
        drift[k] = abs(Hh[0] - Hh[1]) / abs(H[k])
    return Dwell(f, H, th, dd, dist, drift, H_load), sim


def notch_from_points(freq_hz, H) -> Notch:
    """The notch of ``|H|`` through a few frequency points (a stepped sine): the second-order zero
    pair over a local linear trend in ``log|H|`` (as :func:`notch`), least squares over all points."""
    fi = np.asarray(freq_hz, float)
    g = np.log(np.abs(np.asarray(H)))
    i = int(np.argmin(g))
    if i in (0, fi.size - 1):
        raise ValidationError("freqs_hz", f"no interior minimum of |H| between {fi[0]:.4g} and {fi[-1]:.4g} Hz "
                                          "(the notch is outside the dwell frequencies)")
    p = np.polyfit(fi[i - 1:i + 2], g[i - 1:i + 2], 2)
    fn = float(-p[1] / (2 * p[0])) if p[0] > 0 else float(fi[i])

    def resid(x):
        fz, z, lc, sl = x
        r = fi / fz
        return g - (lc + sl * np.log(r) + np.log(np.abs(1 - r ** 2 + 2j * z * r)))

    sol = least_squares(resid, [fn, 0.05, float(g[i]) - np.log(0.1), 0.0],
                        bounds=([fi[0], 1e-4, -np.inf, -np.inf], [fi[-1], 1.0, np.inf, np.inf]))
    depth = 20 / np.log(10) * float(min(g[:i].max(), g[i + 1:].max()) - g[i])
    return Notch(float(sol.x[0]), float(sol.x[1]), depth)
