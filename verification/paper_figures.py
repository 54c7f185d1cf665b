"""The paper's result figures on a FEM case: Figs. 5, 6 and 7.

* **Fig. 5**, servo loop break of one actuator as a Nichols chart (SPEC 4.3: opened at its valve
  torque summing junction, every other loop closed): MASV's static approximation (only the gimbal
  modes dynamic, every elastic mode static), MASV with the elastic modes up to the case's cutoff
  dynamic (:func:`fig5_dynamic_cutoff_hz`: the contrast is the elastic modes' effect), and the
  simplex model of the same actuator.  The simplex equivalent (paper Section 2) takes
  the actuator's parameters, the engine inertia ``J_n`` about the gimbal axis the actuator drives,
  its moment arm ``R`` (Eq. 2), the load spring ``K_L = K_s`` with every elastic mode static
  (Eq. 52, exact residual) and the gimbal stiffness ``K_n`` (gimbal spring plus gravity) on that axis.
* **Fig. 6**, ``K_s`` against the cutoff (Eq. 52), one panel per actuator
  (:func:`masv.plots.ks_convergence`, whose caption defines each curve).
* **Fig. 7**, the piston transfer function ``x_a/i_c`` of one actuator (MASV, and Exudyn when
  linearised) with the load resonance ``f_L`` (SPEC 4.3, actuators rigid) and the piston notch marked.

Curves are evaluated on adaptive grids (:mod:`masv.grid`) so that lightly damped peaks and notches
are resolved.  Library code: figures are returned (``matplotlib.figure.Figure``) with their
captions (:func:`masv.plots.captioned`), never shown.
"""
from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure

from masv import plots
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

#: Fig. 5: the cutoff of the static approximation, below every elastic mode (only the gimbal modes dynamic).
RIGID_ONLY_HZ = 1e-9
#: Fig. 5: with a case cutoff below the first elastic mode, the "dynamic modes" curve takes this
#: factor above the first elastic mode instead (so that it differs from the static approximation).
ABOVE_FIRST_ELASTIC = 1.25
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


def fig5_dynamic_cutoff_hz(f) -> float:
    """Fig. 5's "dynamic modes" cutoff: the case's ``f_c`` (the model V8 verifies) when it lets at
    least one elastic mode be dynamic, else :data:`ABOVE_FIRST_ELASTIC` above the first elastic mode."""
    md = f.modal
    elastic = md.frequencies_hz[md.n_rigid:]
    fc = float(f.settings.cutoff_hz)
    if elastic.size and fc < elastic[0]:
        fc = float(ABOVE_FIRST_ELASTIC * elastic[0])
    return fc


def fig5_loop_break(f, j: int = 0) -> Figure:
    """Paper Fig. 5 for actuator ``j`` (module docstring)."""
    from .formulations import build_masv_model

    a = f.hardware.actuators[j]
    md = f.modal
    elastic = md.frequencies_hz[md.n_rigid:]
    fc = fig5_dynamic_cutoff_hz(f)
    n_dyn = int(np.sum(elastic <= fc))
    act, load = simplex_equivalent(f, j)
    simplex = build_masv(simplex_modal_data(load, actuator_name=a.name, engine_name=a.engine), act)
    curves = {"MASV static approximation": (build_masv_model(md, f.hardware, f.settings, cutoff_hz=RIGID_ONLY_HZ), j),
              f"MASV, {n_dyn} elastic modes to {fc:g} Hz dynamic": (build_masv_model(md, f.hardware, f.settings,
                                                                                    cutoff_hz=fc), j),
              "simplex model": (simplex, 0)}
    loops, freqs = {}, {}
    for lbl, (m, jj) in curves.items():
        freqs[lbl], loops[lbl] = adaptive_response(lambda x, m=m, jj=jj: loop_break_response(m, jj, x),
                                                   *NICHOLS_BAND_HZ, N_START)
    caption = (f"Paper Fig. 5, {f.case.name}: Nichols chart of the servo loop of {a.name} opened at its valve torque "
               f"summing junction, every other loop closed (SPEC 4.3), dots at 1-2-5 Hz. MASV static approximation: "
               f"only the {md.n_gimbal_modes} gimbal modes dynamic, every elastic mode static with the exact residual "
               f"(Eq. 52). MASV with modes to {fc:g} Hz: the {n_dyn} elastic modes up to that cutoff dynamic (first "
               f"elastic mode {elastic[0] if elastic.size else float('nan'):.3g} Hz), the rest static. Simplex model "
               f"(paper Section 2): J_n {load.J_n:.0f} kg m^2, R {load.R:.2f} m, K_L = K_s {load.K_L:.3g} N/m, "
               f"K_n {load.K_n:.3g} N m/rad. The difference between the first two curves is what the elastic modes "
               f"do to the loop.")
    fig = plots.nichols(loops, f"{f.case.name}: servo loop break {a.name}, other loops closed (paper Fig. 5)",
                        freqs_hz=freqs, caption=caption)
    ax = fig.axes[0]
    # an undamped resonance has no finite peak: show 40 dB above the highest MASV peak
    top = max(float(np.max(20 * np.log10(np.abs(L)))) for lbl, L in loops.items() if lbl.startswith("MASV"))
    ax.set_ylim(top=top + 40.0)
    ax.legend(fontsize="x-small")
    return fig


def fig6_load_stiffness(f) -> Figure:
    """Paper Fig. 6: ``K_s`` against the cutoff, one panel per actuator (:func:`masv.plots.ks_convergence`)."""
    return plots.ks_convergence(load_stiffness_convergence(f.modal),
                                f"{f.case.name}: K_s against the cutoff f_c (paper Fig. 6)")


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
    _mark_f_L_and_notch(ax_m, ax_p, fr, 20 * np.log10(np.abs(H)), f_L, f_notch)
    for ax in (ax_m, ax_p):
        ax.grid(True, which="both", alpha=0.3)
    ax_m.set_ylabel("|x_a/i_c|, dB re m/A")
    ax_p.set_ylabel("phase, deg")
    ax_p.set_xlabel("frequency, Hz")
    ax_m.legend(fontsize="small", loc="lower left")
    ax_m.set_title(f"{f.case.name}: x_a/i_c [{a.name}] (paper Fig. 7, {fr.size} pts)")
    return plots.captioned(fig, (
        f"Paper Fig. 7, {f.case.name}: the piston transfer function x_a/i_c of {a.name}, MASV (solid)"
        + (" and the Exudyn linearisation (dashed)" if len(curves) > 1 else "")
        + f". Triangle: the load resonance f_L = {f_L:.3f} Hz (SPEC 4.3, closed-loop mode with the actuators "
          f"rigid); circle: the piston notch, the |x_a/i_c| minimum at {f_notch:.3f} Hz; the notch lies at the load "
          f"resonance (paper Eq. 10), here {abs(f_notch - f_L):.3f} Hz apart."))


def _mark_f_L_and_notch(ax_m, ax_p, fr, db, f_L: float, f_notch: float) -> None:
    """f_L as a triangle above the curve with its label on top, the notch as a circle on the curve's
    minimum with its label below: two frequencies that nearly coincide stay readable."""
    lf = np.log(fr)
    if np.isfinite(f_L):
        y = float(np.interp(np.log(f_L), lf, db))
        ax_m.plot(f_L, y + 6.0, "v", color="C3", ms=9, label=f"load resonance f_L {f_L:.2f} Hz")
        ax_m.annotate(f"f_L {f_L:.2f} Hz", (f_L, y + 6.0), xytext=(8, 10), textcoords="offset points",
                      fontsize=8, color="C3")
        ax_p.axvline(f_L, color="C3", lw=0.8, ls=":")
    if np.isfinite(f_notch):
        y = float(np.interp(np.log(f_notch), lf, db))
        ax_m.plot(f_notch, y, "o", color="C2", ms=7, mfc="none", mew=1.6, label=f"piston notch {f_notch:.2f} Hz")
        ax_m.annotate(f"notch {f_notch:.2f} Hz", (f_notch, y), xytext=(10, -4), textcoords="offset points",
                      fontsize=8, color="C2")


def paper_figures(f, j: int = 0, with_fig6: bool = True) -> dict:
    """``{name: (figure, check_id)}``: Figs. 5 (beside V8), 6 (V10) and 7 (V8) of actuator ``j``;
    ``with_fig6=False`` leaves out Fig. 6, which the verification report draws with V10."""
    out = {"paper_fig5_loop_break": (fig5_loop_break(f, j), "V8")}
    if with_fig6:
        out["paper_fig6_load_stiffness"] = (fig6_load_stiffness(f), "V10")
    out["paper_fig7_piston"] = (fig7_piston(f, j), "V8")
    return out
