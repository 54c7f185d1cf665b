"""Plots a person would rather look at than read: Bode, Nichols, step and K_s convergence.

Every function builds a ``matplotlib.figure.Figure`` without pyplot (no global state, no display
needed) and returns it; save it with ``fig.savefig(path)``.  Curves are given as ``{label: data}``
so that several formulations overlay (MASV solid, Exudyn dashed, ...).
"""
from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure

_STYLES = ["-", "--", ":", "-."]


def bode(freqs_hz, responses: dict, title: str = "", unit: str = "") -> Figure:
    """Magnitude (dB) and phase (deg) of complex responses ``{label: H(f)}`` against frequency (Hz)."""
    fig = Figure(figsize=(7, 5.5), layout="constrained")
    ax_m, ax_p = fig.subplots(2, 1, sharex=True)
    for i, (label, H) in enumerate(responses.items()):
        f = freqs_hz[label] if isinstance(freqs_hz, dict) else freqs_hz
        H = np.asarray(H)
        ls = _STYLES[i % len(_STYLES)]
        ax_m.semilogx(f, 20 * np.log10(np.abs(H)), ls, label=label)
        ax_p.semilogx(f, np.degrees(np.unwrap(np.angle(H))), ls, label=label)
    ax_m.set_ylabel(f"magnitude, dB{' re ' + unit if unit else ''}")
    ax_p.set_ylabel("phase, deg")
    ax_p.set_xlabel("frequency, Hz")
    for ax in (ax_m, ax_p):
        ax.grid(True, which="both", alpha=0.3)
    ax_m.legend(fontsize="small")
    ax_m.set_title(title)
    return fig


def nichols(loops: dict, title: str = "", margins: dict | None = None) -> Figure:
    """Nichols chart (open-loop gain dB against phase deg) of loop breaks ``{label: L(f)}``.

    ``margins`` optionally maps a label to a :class:`masv.margins.Margins` to annotate.
    """
    fig = Figure(figsize=(7, 5.5), layout="constrained")
    ax = fig.subplots()
    lo = -180.0                       # lowest phase any curve reaches
    for i, (label, L) in enumerate(loops.items()):
        L = np.asarray(L)
        ph = np.degrees(np.unwrap(np.angle(L)))
        # shift so the low-frequency phase lies in (-360, 0]
        ph = ph - 360.0 * np.ceil(ph[0] / 360.0)
        text = label
        if margins and label in margins:
            mg = margins[label]
            text = f"{label}: GM {mg.gain_margin_db:.1f} dB, PM {mg.phase_margin_deg:.1f} deg"
        ax.plot(ph, 20 * np.log10(np.abs(L)), _STYLES[i % len(_STYLES)], label=text)
        lo = min(lo, ph.min())
    # the critical point -1 on every branch of the unwrapped phase the curves visit: -180, -540, ...
    crit = -180.0 - 360.0 * np.arange(np.floor((-180.0 - lo) / 360.0) + 1)
    ax.plot(crit, np.zeros_like(crit), "r+", markersize=14, mew=2)
    ax.axhline(0, color="0.6", lw=0.8)
    ax.set_xlabel("open-loop phase, deg")
    ax.set_ylabel("open-loop gain, dB")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize="small")
    ax.set_title(title or "servo loop break (Nichols)")
    return fig


def step(responses: dict, title: str = "", ylabel: str = "") -> Figure:
    """Time responses ``{label: (t, y)}``."""
    fig = Figure(figsize=(7, 4), layout="constrained")
    ax = fig.subplots()
    for i, (label, (t, y)) in enumerate(responses.items()):
        ax.plot(t, y, _STYLES[i % len(_STYLES)], label=label)
    ax.set_xlabel("time, s")
    ax.set_ylabel(ylabel)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize="small")
    ax.set_title(title)
    return fig


def ks_convergence(conv, title: str = "") -> Figure:
    """``K_s`` per actuator against cutoff frequency (paper Figure 6): static set above ``f_c`` with and
    without the exact residual, the modes up to ``f_c`` (dashed), the exact limit (thin line)."""
    fig = Figure(figsize=(7, 4.5), layout="constrained")
    ax = fig.subplots()
    for j, name in enumerate(conv.actuator_names):
        line, = ax.loglog(conv.cutoff_hz, conv.K_s[:, j], ":", label=f"{name} truncated sum")
        if conv.K_s_residual is not None:
            ax.loglog(conv.cutoff_hz, conv.K_s_residual[:, j], "-", color=line.get_color(),
                      label=f"{name} with exact residual")
        if getattr(conv, "K_s_cumulative", None) is not None:
            ax.loglog(conv.cutoff_hz, conv.K_s_cumulative[:, j], "--", color=line.get_color(), lw=0.9,
                      label=f"{name} modes up to f_c")
        if conv.K_s_exact is not None:
            ax.axhline(conv.K_s_exact[j], color=line.get_color(), lw=0.6, alpha=0.5)
    ax.set_xlabel("cutoff frequency f_c, Hz")
    ax.set_ylabel("static load stiffness K_s, N/m")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize="x-small", ncol=2)
    ax.set_title(title or "K_s convergence (paper Figure 6)")
    return fig
