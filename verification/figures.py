"""Figures of the verification checks that are not plain Bode/Nichols/step overlays (those are
``masv.plots``): the V8 error against frequency and the V10 convergence with the cutoff.

Each function builds a ``matplotlib.figure.Figure`` without pyplot and returns it.
"""
from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure


def response_errors(freqs_hz, pairs: dict, tol_db: float, tol_deg: float, dynamic_range_db: float,
                    title: str = "") -> Figure:
    """Magnitude (dB) and phase (deg) differences of ``{label: (H_ref, H)}`` against frequency.

    Only the frequencies where ``|H_ref|`` is within ``dynamic_range_db`` of its own peak are
    drawn (the ones the V8 check measures); the tolerances are the dashed red lines."""
    f = np.asarray(freqs_hz, float)
    fig = Figure(figsize=(7, 5.5), layout="constrained")
    ax_m, ax_p = fig.subplots(2, 1, sharex=True)
    for label, (H_ref, H) in pairs.items():
        H_ref, H = np.asarray(H_ref), np.asarray(H)
        mag = np.abs(H_ref)
        keep = mag >= mag.max() * 10 ** (-dynamic_range_db / 20)
        with np.errstate(divide="ignore", invalid="ignore"):
            db = np.where(keep, 20 * np.log10(np.abs(H) / mag), np.nan)
            deg = np.where(keep, np.degrees(np.angle(H / H_ref)), np.nan)
        ax_m.semilogx(f, db, label=label)
        ax_p.semilogx(f, deg, label=label)
    for ax, t, unit in ((ax_m, tol_db, "dB"), (ax_p, tol_deg, "deg")):
        ax.axhline(t, color="r", ls="--", lw=1)
        ax.axhline(-t, color="r", ls="--", lw=1, label=f"tolerance +-{t:g} {unit}")
        ax.grid(True, which="both", alpha=0.3)
    ax_m.set_ylabel("magnitude difference, dB")
    ax_p.set_ylabel("phase difference, deg")
    ax_p.set_xlabel("frequency, Hz")
    ax_m.legend(fontsize="small")
    ax_m.set_title(title)
    return fig


def mode_count_convergence(n_modes, err_resvec, err_paper, cutoff_hz: float) -> Figure:
    """Largest relative pendulum / load-resonance error against the FEM mode count, at one cutoff."""
    fig = Figure(figsize=(6.5, 4), layout="constrained")
    ax = fig.subplots()
    ax.semilogy(n_modes, np.maximum(err_resvec, 1e-16), "o-", label="gimbal residual vectors (SPEC 4.6)")
    ax.semilogy(n_modes, np.maximum(err_paper, 1e-16), "s--", label="paper's form (gimbal loads on computed modes only)")
    ax.set_xlabel("elastic FEM modes computed")
    ax.set_ylabel("max relative error vs full FEM")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend()
    ax.set_title(f"V10: convergence with the FEM mode count (f_c {cutoff_hz:g} Hz)")
    return fig


def cutoff_convergence(cutoffs_hz, err_residual, err_truncated, title: str = "V10: convergence with the cutoff") -> Figure:
    """Largest relative pendulum-frequency error against the cutoff, with and without the residual."""
    fig = Figure(figsize=(6.5, 4), layout="constrained")
    ax = fig.subplots()
    ax.semilogy(cutoffs_hz, np.maximum(err_residual, 1e-16), "o-", label="with exact residual")
    ax.semilogy(cutoffs_hz, np.maximum(err_truncated, 1e-16), "s--", label="truncated (no residual)")
    ax.set_xlabel("cutoff frequency f_c, Hz")
    ax.set_ylabel("max relative error of pendulum frequencies")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend()
    ax.set_title(title)
    return fig
