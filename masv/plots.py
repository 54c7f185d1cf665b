"""Plots a person would rather look at than read: Bode, Nichols, step and K_s convergence.

Every function builds a ``matplotlib.figure.Figure`` without pyplot (no global state, no display
needed) and returns it; save it with ``fig.savefig(path)``.  Curves are given as ``{label: data}``
so that several formulations overlay (MASV solid, Exudyn dashed, ...).

A figure carries its caption as its matplotlib label (:func:`captioned`, :func:`caption_of`): the
sentence a report prints under it, saying what each curve is and what the figure is judged by.
"""
from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure
from matplotlib.ticker import LogLocator, NullFormatter

_STYLES = ["-", "--", ":", "-."]
#: Frequencies marked on Nichols curves (Hz): 1-2-5 per decade.
_MARKS_HZ = np.array([m * 10.0 ** d for d in range(-2, 4) for m in (1, 2, 5)])


def captioned(fig: Figure, text: str) -> Figure:
    """``fig`` with ``text`` as its caption (the figure's label); returns ``fig``."""
    fig.set_label(str(text))
    return fig


def caption_of(fig) -> str:
    """The caption set by :func:`captioned`, or "" when there is none."""
    get = getattr(fig, "get_label", None)
    return str(get() or "") if get else ""


def bode(freqs_hz, responses: dict, title: str = "", unit: str = "", caption: str = "") -> Figure:
    """Magnitude (dB) and phase (deg) of complex responses ``{label: H(f)}`` against frequency (Hz).

    On a common grid the phase of every further curve is drawn on the 360-deg branch nearest the
    first curve's: two responses whose zeros pass on opposite sides of a notch then differ by their
    actual phase difference, not by a whole turn of unwrapping."""
    fig = Figure(figsize=(7, 5.5), layout="constrained")
    ax_m, ax_p = fig.subplots(2, 1, sharex=True)
    first = None
    for i, (label, H) in enumerate(responses.items()):
        f = freqs_hz[label] if isinstance(freqs_hz, dict) else freqs_hz
        H = np.asarray(H)
        ls = _STYLES[i % len(_STYLES)]
        ph = np.degrees(np.unwrap(np.angle(H)))
        if first is None:
            first = ph
        elif not isinstance(freqs_hz, dict) and ph.shape == first.shape:
            ph = first + (ph - first + 180.0) % 360.0 - 180.0
        ax_m.semilogx(f, 20 * np.log10(np.abs(H)), ls, label=label)
        ax_p.semilogx(f, ph, ls, label=label)
    ax_m.set_ylabel(f"magnitude, dB{' re ' + unit if unit else ''}")
    ax_p.set_ylabel("phase, deg")
    ax_p.set_xlabel("frequency, Hz")
    for ax in (ax_m, ax_p):
        ax.grid(True, which="both", alpha=0.3)
    ax_m.legend(fontsize="small")
    ax_m.set_title(title)
    return captioned(fig, caption or f"Bode plot of {title}: " + ", ".join(responses) + " overlaid")


def nichols_phase_deg(L) -> np.ndarray:
    """Unwrapped phase (deg) of ``L``, shifted so its first value lies in (-360, 0]."""
    ph = np.degrees(np.unwrap(np.angle(np.asarray(L))))
    return ph - 360.0 * np.ceil(ph[0] / 360.0)


def _mark_frequencies(ax, f, ph, g, color, annotate: bool) -> None:
    """Dots at the 1-2-5 frequencies inside ``f`` on one Nichols curve, labelled when ``annotate``."""
    marks = _MARKS_HZ[(_MARKS_HZ >= f[0]) & (_MARKS_HZ <= f[-1])]
    lf = np.log(f)
    pm, gm = np.interp(np.log(marks), lf, ph), np.interp(np.log(marks), lf, g)
    ax.plot(pm, gm, "o", color=color, ms=3.5)
    if annotate:
        for fm, x, y in zip(marks, pm, gm):
            ax.annotate(f"{fm:g} Hz", (x, y), xytext=(4, 3), textcoords="offset points", fontsize=7, color=color)


def _margin_points(ax, f, ph, g, mg, color) -> None:
    """The gain-margin point (phase crossover) and the phase-margin point (gain crossover) of one
    curve, each joined to the critical point it is measured from."""
    lf = np.log(f)
    if np.isfinite(mg.phase_crossover_hz) and f[0] <= mg.phase_crossover_hz <= f[-1]:
        x = float(np.interp(np.log(mg.phase_crossover_hz), lf, ph))
        y = float(np.interp(np.log(mg.phase_crossover_hz), lf, g))
        ax.plot([x, x], [y, 0.0], ":", color=color, lw=1.2)
        ax.plot(x, y, "s", color=color, ms=7, mfc="none", mew=1.6)
        ax.annotate(f"GM {mg.gain_margin_db:.1f} dB\nat {mg.phase_crossover_hz:.3g} Hz", (x, y), xytext=(-8, 6),
                    textcoords="offset points", fontsize=8, color=color, ha="right", va="bottom")
    if np.isfinite(mg.gain_crossover_hz) and f[0] <= mg.gain_crossover_hz <= f[-1]:
        x = float(np.interp(np.log(mg.gain_crossover_hz), lf, ph))
        crit = -180.0 + 360.0 * np.round((x + 180.0) / 360.0)
        ax.plot([x, crit], [0.0, 0.0], ":", color=color, lw=1.2)
        ax.plot(x, 0.0, "D", color=color, ms=6, mfc="none", mew=1.6)
        ax.annotate(f"PM {mg.phase_margin_deg:.1f} deg\nat {mg.gain_crossover_hz:.3g} Hz", (x, 0.0), xytext=(8, 8),
                    textcoords="offset points", fontsize=8, color=color)


def nichols(loops: dict, title: str = "", margins: dict | None = None, freqs_hz=None, caption: str = "") -> Figure:
    """Nichols chart (open-loop gain dB against phase deg) of loop breaks ``{label: L(f)}``.

    ``margins`` optionally maps a label to a :class:`masv.margins.Margins`, drawn as its margin
    points; ``freqs_hz``, the frequencies of ``L`` (one array for all, or ``{label: array}``),
    adds frequency marks (1-2-5 Hz per decade) on every curve, labelled on the first.
    """
    fig = Figure(figsize=(7, 5.5), layout="constrained")
    ax = fig.subplots()
    lo = -180.0                       # lowest phase any curve reaches
    for i, (label, L) in enumerate(loops.items()):
        L = np.asarray(L)
        ph, g = nichols_phase_deg(L), 20 * np.log10(np.abs(L))
        text = label
        mg = (margins or {}).get(label)
        if mg is not None:
            text = f"{label}: GM {mg.gain_margin_db:.1f} dB, PM {mg.phase_margin_deg:.1f} deg"
        line, = ax.plot(ph, g, _STYLES[i % len(_STYLES)], label=text)
        f = freqs_hz.get(label) if isinstance(freqs_hz, dict) else freqs_hz
        if f is not None:
            f = np.asarray(f, float)
            _mark_frequencies(ax, f, ph, g, line.get_color(), annotate=i == 0)
            if mg is not None:
                _margin_points(ax, f, ph, g, mg, line.get_color())
        lo = min(lo, ph.min())
    # the critical point -1 on every branch of the unwrapped phase the curves visit: -180, -540, ...
    crit = -180.0 - 360.0 * np.arange(np.floor((-180.0 - lo) / 360.0) + 1)
    ax.plot(crit, np.zeros_like(crit), "r+", markersize=14, mew=2, label="critical point -1 (0 dB, -180 deg)")
    ax.axhline(0, color="0.6", lw=0.8)
    ax.set_xlabel("open-loop phase, deg")
    ax.set_ylabel("open-loop gain, dB")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize="small")
    ax.set_title(title or "servo loop break (Nichols)")
    if not caption:
        caption = (f"Nichols chart of {title or 'the servo loop break'}: " + ", ".join(loops)
                   + (", dots at 1-2-5 Hz" if freqs_hz is not None else "")
                   + ("; square: gain margin at the phase crossover, diamond: phase margin at the gain crossover"
                      if margins and freqs_hz is not None else "") + "; red cross: the critical point")
    return captioned(fig, caption)


def step(responses: dict, title: str = "", ylabel: str = "", caption: str = "") -> Figure:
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
    return captioned(fig, caption or f"{title}: " + ", ".join(responses) + " overlaid")


#: What each curve of :func:`ks_convergence` is (its caption and the JSON of ``masv convergence``).
KS_CURVES = {
    "with exact residual": "every mode above f_c static, with the exact residual of the modes not computed "
                           "(the K_s = 1/C_s of MASV's partition at that cutoff, Eq. 52)",
    "truncated sum": "the computed modes above f_c static, no residual (it rises without bound as f_c passes the "
                     "last computed mode)",
    "modes up to f_c": "1 / sum of gamma^2/omega^2 over the elastic modes up to f_c only (the purely modal estimate; "
                       "it falls towards the limit as modes are added)",
    "every elastic mode static": "the limit, the load spring K_L the actuator sees (thin horizontal line)",
}


def ks_convergence(conv, title: str = "", caption: str = "") -> Figure:
    """``K_s`` against the cutoff frequency (paper Figure 6), one small panel per actuator with the
    curves of :data:`KS_CURVES` and one legend for all."""
    m = len(conv.actuator_names)
    cols = min(m, 4)
    rows = int(np.ceil(m / cols))
    fig = Figure(figsize=(2.6 * cols + 0.8, 2.3 * rows + 1.2), layout="constrained")
    axes = np.atleast_1d(fig.subplots(rows, cols, sharex=True, squeeze=False)).ravel()
    styles = {"with exact residual": dict(ls="-", color="C0", lw=1.6),
              "truncated sum": dict(ls=":", color="C1", lw=1.4),
              "modes up to f_c": dict(ls="--", color="C2", lw=1.2),
              "every elastic mode static": dict(ls="-", color="0.35", lw=0.8)}
    for j, (ax, name) in enumerate(zip(axes, conv.actuator_names)):
        data = {"with exact residual": conv.K_s_residual, "truncated sum": conv.K_s,
                "modes up to f_c": getattr(conv, "K_s_cumulative", None)}
        for key, K in data.items():
            if K is not None:
                ax.loglog(conv.cutoff_hz, K[:, j], label=key, **styles[key])
        if conv.K_s_exact is not None:
            ax.axhline(conv.K_s_exact[j], label="every elastic mode static", **styles["every elastic mode static"])
        # the limits follow the bounded curves: the truncated sum leaves the panel where it diverges
        bounded = [K[:, j] for key, K in data.items() if K is not None and key != "truncated sum"]
        if conv.K_s_exact is not None:
            bounded.append(np.atleast_1d(conv.K_s_exact[j]))
        v = np.concatenate(bounded) if bounded else np.array([])
        v = v[np.isfinite(v) & (v > 0)]
        if v.size:
            ax.set_ylim(v.min() / 1.5, v.max() * 1.5)
        ax.set_title(name, fontsize="small")
        ax.grid(True, which="both", alpha=0.3)
        ax.tick_params(labelsize=7)
        ax.xaxis.set_major_locator(LogLocator(numticks=4))
        ax.yaxis.set_major_locator(LogLocator(numticks=3))
        ax.yaxis.set_minor_formatter(NullFormatter())
        ax.xaxis.set_minor_formatter(NullFormatter())
    for ax in axes[m:]:
        ax.set_visible(False)
    handles, labels = axes[0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="outside lower center", ncol=min(len(labels), 4 if cols > 2 else 2),
               fontsize="small")
    for ax in axes[max(m - cols, 0):m]:
        ax.set_xlabel("cutoff f_c, Hz", fontsize="small")
    fig.supylabel("static load stiffness K_s, N/m", fontsize="small")
    fig.suptitle(title or "K_s against the cutoff (paper Figure 6)", fontsize="medium")
    present = [k for k in KS_CURVES if k != "modes up to f_c" or getattr(conv, "K_s_cumulative", None) is not None]
    return captioned(fig, caption or ("Paper Fig. 6, the static load stiffness K_s of each actuator against the "
                                      "cutoff f_c, one panel per actuator: " + "; ".join(f"{k}: {KS_CURVES[k]}"
                                                                                          for k in present)))
