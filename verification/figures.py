"""Figures of the verification checks that are not plain Bode/Nichols/step overlays (those are
``masv.plots``): the V8 error against frequency and the V10 convergence with the cutoff.

Each function builds a ``matplotlib.figure.Figure`` without pyplot, in the metric of the check it
supports and against that check's tolerance, and returns it with its caption
(:func:`masv.plots.captioned`).
"""
from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure

from masv.plots import captioned


def _tolerance_lines(ax, t: float, unit: str, symmetric: bool = True) -> None:
    ax.axhline(t, color="r", ls="--", lw=1, label=f"tolerance {'+-' if symmetric else ''}{t:g}{unit}")
    if symmetric:
        ax.axhline(-t, color="r", ls="--", lw=1)


def response_errors(freqs_hz, pairs: dict, tol_db: float, tol_deg: float, dynamic_range_db: float,
                    title: str = "", cross: dict | None = None, tol_cross: float | None = None) -> Figure:
    """V8's response errors against frequency, each in the metric V8 judges it by.

    ``pairs`` ``{label: (H_ref, H)}`` (direct strokes, gimbal angles): magnitude (dB) and phase
    (deg) differences, drawn only where ``|H_ref|`` is within ``dynamic_range_db`` of its own peak
    (the frequencies V8 measures), against ``+-tol_db`` and ``+-tol_deg``.  ``cross``
    ``{label: (H_ref, H, level)}`` (cross-coupling strokes): ``|H - H_ref| / level``, the error as a
    fraction of the direct path's peak ``level``, against ``tol_cross``; a cross path is not judged
    in relative dB (near its zeros that is meaningless)."""
    f = np.asarray(freqs_hz, float)
    cross = cross or {}
    n = 3 if cross else 2
    fig = Figure(figsize=(7, 2.6 * n + 0.6), layout="constrained")
    axes = fig.subplots(n, 1, sharex=True)
    ax_m, ax_p = axes[0], axes[1]
    for label, (H_ref, H) in pairs.items():
        H_ref, H = np.asarray(H_ref), np.asarray(H)
        mag = np.abs(H_ref)
        keep = mag >= mag.max() * 10 ** (-dynamic_range_db / 20)
        with np.errstate(divide="ignore", invalid="ignore"):
            db = np.where(keep, 20 * np.log10(np.abs(H) / mag), np.nan)
            deg = np.where(keep, np.degrees(np.angle(H / H_ref)), np.nan)
        ax_m.semilogx(f, db, label=label)
        ax_p.semilogx(f, deg, label=label)
    _tolerance_lines(ax_m, tol_db, " dB")
    _tolerance_lines(ax_p, tol_deg, " deg")
    ax_m.set_ylabel("magnitude difference, dB")
    ax_p.set_ylabel("phase difference, deg")
    ax_m.set_title(title)
    if cross:
        ax_c = axes[2]
        e_all = []
        for k, (label, (H_ref, H, level)) in enumerate(cross.items()):
            e = np.abs(np.asarray(H) - np.asarray(H_ref)) / level
            e_all.append(e[np.isfinite(e) & (e > 0)])
            ax_c.loglog(f, e, color=f"C{len(pairs) + k}", label=label)
        _tolerance_lines(ax_c, tol_cross, "", symmetric=False)
        e_all = np.concatenate(e_all)
        # log scale: an error far below the tolerance stays visible; at least four decades under it
        lo = min(float(e_all.min()) / 3.0, tol_cross * 1e-4) if e_all.size else tol_cross * 1e-4
        ax_c.set_ylim(lo, max(float(e_all.max()) * 3.0 if e_all.size else 0.0, tol_cross * 3.0))
        ax_c.set_ylabel("|difference| / direct peak")
        ax_c.legend(fontsize="small", loc="best")
    for ax in axes:
        ax.grid(True, which="both", alpha=0.3)
    axes[-1].set_xlabel("frequency, Hz")
    ax_m.legend(fontsize="small")
    text = (f"V8, Exudyn linearised against MASV. Top two panels: magnitude (dB) and phase (deg) difference of "
            f"{', '.join(pairs)}, drawn where the MASV response is within {dynamic_range_db:g} dB of its peak, "
            f"against V8's tolerance +-{tol_db:g} dB / +-{tol_deg:g} deg.")
    if cross:
        text += (f" Bottom panel: the cross-coupling path{'s' if len(cross) > 1 else ''} {', '.join(cross)}, judged "
                 f"as |H_Exudyn - H_MASV| over the peak of the direct stroke response of the same command, against "
                 f"V8's tolerance {tol_cross:g}.")
    return captioned(fig, text)


def _two_curves(x, first, second, labels, xlabel: str, ylabel: str, title: str, tol_rel=None, tol_label="") -> Figure:
    """Two error curves on a log axis (circles, squares) with an optional tolerance line."""
    fig = Figure(figsize=(6.5, 4), layout="constrained")
    ax = fig.subplots()
    ax.semilogy(x, np.maximum(first, 1e-16), "o-", label=labels[0])
    ax.semilogy(x, np.maximum(second, 1e-16), "s--", label=labels[1])
    if tol_rel is not None:
        ax.axhline(tol_rel, color="r", ls="--", lw=1, label=tol_label)
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend()
    ax.set_title(title)
    return fig


def mode_count_convergence(n_modes, err_resvec, err_paper, cutoff_hz: float, tol_rel: float | None = None) -> Figure:
    """Largest relative pendulum / load-resonance error against the FEM mode count, at one cutoff."""
    fig = _two_curves(n_modes, err_resvec, err_paper,
                      ("gimbal residual vectors (SPEC 4.6)", "paper's form (gimbal loads on computed modes only)"),
                      "elastic FEM modes computed", "max relative error vs full FEM",
                      f"V10: convergence with the FEM mode count (f_c {cutoff_hz:g} Hz)", tol_rel,
                      f"tolerance {tol_rel:g} at the case's count" if tol_rel is not None else "")
    return captioned(fig, f"V10: the largest relative error of MASV's pendulum and load-resonance frequencies against "
                          f"the full FEM at f_c = {cutoff_hz:g} Hz, against the number of FE eigenmodes computed, with "
                          "the gimbal ports' residual vectors (circles) and in the paper's form, where the gimbal loads "
                          "act on the computed modes only (squares); V10 requires the first not to grow with the count"
                          + (f" and to be at most {tol_rel:g} at the case's count" if tol_rel is not None else ""))


def cutoff_convergence(cutoffs_hz, err_residual, err_truncated, title: str = "V10: convergence with the cutoff",
                       tol_rel: float | None = None, gain: float | None = None) -> Figure:
    """Largest relative pendulum-frequency error against the cutoff, with and without the residual."""
    fig = _two_curves(cutoffs_hz, err_residual, err_truncated, ("with exact residual", "truncated (no residual)"),
                      "cutoff frequency f_c, Hz", "max relative error of pendulum frequencies", title, tol_rel,
                      f"tolerance {tol_rel:g} at the largest cutoff" if tol_rel is not None else "")
    return captioned(fig, "V10: the largest relative error of the pendulum frequencies (MASV against the full FEM) "
                          "against the cutoff f_c, with the exact residual of the modes not computed (circles) and "
                          "truncated without it (squares); V10 requires the first not to grow with f_c"
                          + (f", to be smaller than the second by a factor {gain:g} at every cutoff" if gain else "")
                          + (f", and at most {tol_rel:g} at the largest cutoff" if tol_rel is not None else ""))
