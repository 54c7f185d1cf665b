"""The paper's result figures on a FEM case: Figs. 5, 6 and 7.

* **Fig. 5**, servo loop break of one actuator as a Nichols chart (SPEC 4.3: opened at its valve
  torque summing junction, every other loop closed): MASV's static approximation (only the gimbal
  modes dynamic, every elastic mode static), MASV with the modes up to 25 Hz dynamic, and the
  simplex model of the same actuator (dashed).  The simplex equivalent (paper Section 2) takes
  the actuator's parameters, the engine inertia ``J_n`` about the gimbal axis the actuator drives,
  its moment arm ``R`` (Eq. 2), the load spring ``K_L = K_s`` with every elastic mode static
  (Eq. 52, exact residual) and the gimbal stiffness ``K_n`` (gimbal spring plus gravity) on that axis.
* **Fig. 6**, ``K_s`` against the cutoff (Eq. 52), one panel per engine, its actuators' curves in it.
* **Fig. 7**, the piston transfer function ``x_a/i_c`` of one actuator (MASV, and Exudyn when
  linearised) with the load resonance ``f_L`` (SPEC 4.3, actuators rigid) and the piston notch marked.

Curves are evaluated on adaptive grids (:mod:`masv.grid`) so that lightly damped peaks and notches
are resolved.  Library code: figures are returned (``matplotlib.figure.Figure``), never shown.
"""
from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure

from masv import signals as sig
from masv.analysis import (
    load_resonance_modes,
    loop_break_response,
    piston_antiresonance_hz,
)
from masv.frequency import balanced_frequency_response, frequency_response
from masv.grid import adaptive_response
from masv.model import build_masv
from masv.params import RigidLoad
from masv.partition import load_stiffness, load_stiffness_convergence
from masv.physics import gravity_stiffness
from masv.simplex import simplex_modal_data

#: Fig. 5: the dynamic set of the "dynamic modes" curve (Hz), and a cutoff below every elastic mode.
FIG5_DYNAMIC_HZ = 25.0
RIGID_ONLY_HZ = 1e-9
#: Fig. 5 / Fig. 7 bands (Hz) and starting grid sizes (refined adaptively).
NICHOLS_BAND_HZ = (0.1, 200.0)
PISTON_BAND_HZ = (0.5, 60.0)
N_START = 200
#: Piston notch search band (Hz), as the V11 baseline quantities.
NOTCH_BAND_HZ = (2.0, 30.0)


def simplex_equivalent(f, j: int = 0):
    """``(ActuatorParams, RigidLoad)`` of the simplex model of actuator ``j`` (module docstring)."""
    hw, modal = f.hardware, f.modal
    a = hw.actuators[j]
    eng = next(e for e in hw.engines if e.name == a.engine)
    r = a.engine_point - eng.gimbal
    arms = eng.axes.T @ np.cross(r, a.line_of_action)          # gimbal-axis torque per unit force, m (Eq. 2)
    k = int(np.argmax(np.abs(arms)))
    axis = eng.axes[:, k]
    J_n = float(axis @ eng.mass.inertia_about(np.zeros(3)) @ axis)
    K_n = float(axis @ (eng.K_n + gravity_stiffness(eng.mass.mass, hw.gravity, eng.mass.cg)) @ axis)
    D_n = float(axis @ eng.D_n @ axis)
    K_L = float(load_stiffness(modal, RIGID_ONLY_HZ, residual=True)[j])
    return a.params, RigidLoad(J_n=J_n, R=float(abs(arms[k])), K_L=K_L, K_n=K_n, D_n=D_n)


def _phase_deg(L):
    ph = np.degrees(np.unwrap(np.angle(L)))
    return ph - 360.0 * np.ceil(ph[0] / 360.0)


def fig5_loop_break(f, j: int = 0) -> Figure:
    """Paper Fig. 5 for actuator ``j`` (module docstring)."""
    from .formulations import build_masv_model

    name = f.hardware.actuators[j].name
    models = {"static approximation (gimbal modes only dynamic)": build_masv_model(f.modal, f.hardware, f.settings,
                                                                                   cutoff_hz=RIGID_ONLY_HZ),
              f"dynamic modes to {FIG5_DYNAMIC_HZ:g} Hz": build_masv_model(f.modal, f.hardware, f.settings,
                                                                           cutoff_hz=FIG5_DYNAMIC_HZ)}
    act, load = simplex_equivalent(f, j)
    simplex = build_masv(simplex_modal_data(load, actuator_name=name, engine_name=f.hardware.actuators[j].engine), act)
    fig = Figure(figsize=(7.5, 5.5), layout="constrained")
    ax = fig.subplots()
    lo, top = -180.0, 0.0
    curves = [(lbl, m, j, "-") for lbl, m in models.items()]
    curves.append((f"simplex (J_n {load.J_n:.0f} kg m^2, R {load.R:.2f} m, K_L {load.K_L:.3g} N/m)", simplex, 0, "--"))
    for lbl, m, jj, ls in curves:
        fr, L = adaptive_response(lambda x, m=m, jj=jj: loop_break_response(m, jj, x), *NICHOLS_BAND_HZ, N_START)
        ph = _phase_deg(L)
        lo = min(lo, ph.min())
        ax.plot(ph, 20 * np.log10(np.abs(L)), ls, label=f"{lbl} ({fr.size} pts)")
        top = max(top, float(np.max(20 * np.log10(np.abs(L))))) if ls == "-" else top
    crit = -180.0 - 360.0 * np.arange(np.floor((-180.0 - lo) / 360.0) + 1)
    ax.plot(crit, np.zeros_like(crit), "r+", markersize=14, mew=2)
    # an undamped resonance has no finite peak: show 40 dB above the highest MASV peak
    ax.set_ylim(top=top + 40.0)
    ax.axhline(0, color="0.6", lw=0.8)
    ax.set_xlabel("open-loop phase, deg")
    ax.set_ylabel("open-loop gain, dB")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize="x-small")
    ax.set_title(f"{f.case.name}: servo loop break {name}, other loops closed (paper Fig. 5)")
    return fig


def fig6_load_stiffness(f) -> Figure:
    """Paper Fig. 6: ``K_s`` against the cutoff, one panel per engine (module docstring)."""
    conv = load_stiffness_convergence(f.modal)
    hw = f.hardware
    n_e = len(hw.engines)
    cols = min(n_e, 2)
    rows = int(np.ceil(n_e / cols))
    fig = Figure(figsize=(5.0 * cols, 3.6 * rows), layout="constrained")
    axes = np.atleast_1d(fig.subplots(rows, cols, sharex=True, sharey=True, squeeze=False)).ravel()
    for ax, e in zip(axes, hw.engines):
        for jj, a in enumerate(hw.actuators):
            if a.engine != e.name:
                continue
            line, = ax.loglog(conv.cutoff_hz, conv.K_s_residual[:, jj] if conv.K_s_residual is not None else conv.K_s[:, jj],
                              "-", label=f"{a.name}: modes above f_c static + exact residual")
            ax.loglog(conv.cutoff_hz, conv.K_s_cumulative[:, jj], "--", color=line.get_color(), lw=0.9,
                      label=f"{a.name}: modes up to f_c")
            if conv.K_s_exact is not None:
                ax.axhline(conv.K_s_exact[jj], color=line.get_color(), lw=0.6, alpha=0.6)
        ax.set_title(f"engine {e.name}", fontsize="small")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize="xx-small")
    for ax in axes[n_e:]:
        ax.set_visible(False)
    fig.supxlabel("cutoff frequency f_c, Hz")
    fig.supylabel("load stiffness K_s, N/m")
    fig.suptitle(f"{f.case.name}: K_s against the cutoff (paper Fig. 6; thin line: every elastic mode static)")
    return fig


def fig7_piston(f, j: int = 0) -> Figure:
    """Paper Fig. 7: ``x_a/i_c`` of actuator ``j`` with ``f_L`` and the piston notch marked."""
    model = f.masv
    a = f.hardware.actuators[j]
    i_n, o_n = sig.command(a.name), sig.actuator_signal("x_a", a.name)
    fr, H = adaptive_response(lambda x: frequency_response(model, x, [i_n], [o_n])[:, 0, 0], *PISTON_BAND_HZ, N_START)
    curves = {"MASV": H}
    if f.linear is not None:
        ss = f.linear.ss
        r, c = ss.output_labels.index(o_n), ss.input_labels.index(i_n)
        curves["Exudyn linearised"] = balanced_frequency_response(ss.A, ss.B[:, [c]], ss.C[[r]], ss.D[[r]][:, [c]], fr)[:, 0, 0]
    lr = load_resonance_modes(model, model.modal.n_gimbal_modes)
    k = [i for i, d in enumerate(lr.dominant_actuator) if d == a.name]
    f_L = float(lr.frequencies_hz[k[0]]) if k else float("nan")
    f_notch = piston_antiresonance_hz(model, j, band_hz=NOTCH_BAND_HZ, n=800)
    fig = Figure(figsize=(7, 5.5), layout="constrained")
    ax_m, ax_p = fig.subplots(2, 1, sharex=True)
    for (lbl, Hc), ls in zip(curves.items(), ("-", "--")):
        ax_m.semilogx(fr, 20 * np.log10(np.abs(Hc)), ls, label=lbl)
        ax_p.semilogx(fr, np.degrees(np.unwrap(np.angle(Hc))), ls, label=lbl)
    for ax in (ax_m, ax_p):
        if np.isfinite(f_L):
            ax.axvline(f_L, color="C3", lw=0.8, ls=":", label=f"load resonance f_L {f_L:.2f} Hz" if ax is ax_m else None)
        if np.isfinite(f_notch):
            ax.axvline(f_notch, color="C2", lw=0.8, ls="-.", label=f"piston notch {f_notch:.2f} Hz" if ax is ax_m else None)
        ax.grid(True, which="both", alpha=0.3)
    ax_m.set_ylabel("|x_a/i_c|, dB re m/A")
    ax_p.set_ylabel("phase, deg")
    ax_p.set_xlabel("frequency, Hz")
    ax_m.legend(fontsize="small")
    ax_m.set_title(f"{f.case.name}: x_a/i_c [{a.name}] (paper Fig. 7, {fr.size} pts)")
    return fig


def paper_figures(f, j: int = 0) -> dict:
    """``{name: (figure, check_id)}``: Figs. 5 (beside V8), 6 (V10) and 7 (V8) of actuator ``j``."""
    return {"paper_fig5_loop_break": (fig5_loop_break(f, j), "V8"),
            "paper_fig6_load_stiffness": (fig6_load_stiffness(f), "V10"),
            "paper_fig7_piston": (fig7_piston(f, j), "V8")}
