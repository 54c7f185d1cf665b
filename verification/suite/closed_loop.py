"""V8: the closed loop, MASV against the Exudyn linearisation (SPEC 4.3, 7).

Closed-loop eigenvalues below ``eig_max_hz`` (matched one to one), frequency responses of every
direct path ``x_a[j]/i_c[j]``, of cross-coupling paths between actuators and of the gimbal angles,
over ``band_hz`` where each response is within ``V8_DYNAMIC_RANGE_DB`` of its own peak, and the
servo loop break of every actuator (paper Fig. 5: margins; the Nichols overlay for the first).
The direct paths' agreement (largest dB and deg within ``V8_DYNAMIC_RANGE_DB`` of the peak, and
where) is also a table, ``direct_paths``, and one summary finding: the 0.2 dB / 1 deg target.

A failing response check gets a computed diagnosis: the same comparison with every computed mode
dynamic in MASV (is the static partition the cause?) and, if that does not explain it, with gravity
and thrust switched off in both models (is the loaded equilibrium the cause?).
"""
from __future__ import annotations

import math

import numpy as np

from masv import plots
from masv import signals as sig
from masv.analysis import LoopBreaks, loop_break_response, rigid_body_eigenvalues
from masv.frequency import balanced_frequency_response, eigen_frequency_response, frequency_response

from .. import figures
from .. import tolerances as tol
from ..checks import CaseResult, absolute_check, bound_check, flag_check, relative_check
from ..compare import damping_ratio, match_eigenvalues, response_differences, upper_eigenvalues
from .stability import margin_findings

#: The Exudyn eigenvalues are searched up to this factor above ``eig_max_hz`` so that a MASV
#: eigenvalue just below the limit finds its partner just above it.
EIG_SEARCH_MARGIN = 1.2
#: Cross-coupling paths compared: from the first actuator to this many others.
N_CROSS_PATHS = 3
#: A path whose MASV peak is below this fraction of the direct response has no coupling in either
#: model (decoupled by symmetry): nothing to compare.
NO_COUPLING = 1e-9
#: Loop-break grid (Hz, points): dense, because undamped (zeta = 0) resonances are narrow.
LOOP_BREAK_GRID = (0.1, 200.0, 3000)


def exudyn_response(ss_ex, freqs_hz, ins, outs) -> np.ndarray:
    """Exudyn linearised frequency response (n_f, n_out, n_in): the project's own balanced solve
    (``masv.frequency.balanced_frequency_response``), never python-control's, whose method depends
    on whether slycot is installed."""
    rows = [ss_ex.output_labels.index(o) for o in outs]
    cols = [ss_ex.input_labels.index(i) for i in ins]
    return balanced_frequency_response(ss_ex.A, ss_ex.B[:, cols], ss_ex.C[rows], ss_ex.D[np.ix_(rows, cols)], freqs_hz)


def feedback_output(ss_ex, name, params) -> np.ndarray:
    """Row combination of the Exudyn system giving actuator ``name``'s valve feedback torque
    ``k_fb x_a + k_d z_d'`` (Eq. 14), with ``z_d' = -z_d/tau_d + f/A_p`` (SPEC 4.2)."""
    out = ss_ex.output_labels
    xa = ss_ex.C[out.index(sig.actuator_signal("x_a", name))]
    f = ss_ex.C[out.index(sig.actuator_signal("f", name))]
    zd = np.zeros(ss_ex.nstates)
    zd[ss_ex.state_labels.index(sig.actuator_signal("z_d", name))] = 1.0
    return params.k_fb * xa + params.k_d * (-zd / params.tau_d + f / params.A_p)


def exudyn_loop_break(ss_ex, name, params, freqs_hz) -> np.ndarray:
    """Exudyn loop break of actuator ``name`` from its closed loop: ``L = T/(1 - T)`` with
    ``T = (k_fb x_a + k_d z_d') / (k_tm i_c)``.

    ``T`` comes from one eigendecomposition of the balanced state matrix
    (``masv.frequency.eigen_frequency_response``, checked against the balanced direct solve at
    grid frequencies nearest the poles; it falls back to one dense solve per frequency when the
    check fails): the 3,000-point grid of :data:`LOOP_BREAK_GRID` costs one O(n^3) decomposition
    instead of 3,000."""
    b = ss_ex.B[:, [ss_ex.input_labels.index(sig.command(name))]]
    c = feedback_output(ss_ex, name, params)[None, :]
    H, _ = eigen_frequency_response(ss_ex.A, b, c, np.zeros((1, 1)), freqs_hz)
    T = H[:, 0, 0] / params.k_tm
    return T / (1 - T)


def response_pairs(hw) -> tuple[list, list]:
    """``(pairs, direct)``: the (input, output) signal pairs V8 compares, and the direct ones.

    Every direct path ``x_a[j]/i_c[j]``; the first actuator to the strokes of the next
    :data:`N_CROSS_PATHS` (cross-coupling through the structure and engines); each engine's pitch
    angle from its first actuator."""
    direct = [(sig.command(a.name), sig.actuator_signal("x_a", a.name)) for a in hw.actuators]
    pairs = list(direct)
    first = hw.actuators[0]
    for o in hw.actuators[1:1 + N_CROSS_PATHS]:
        pairs.append((sig.command(first.name), sig.actuator_signal("x_a", o.name)))
    for e in hw.engines:
        a_e = [a for a in hw.actuators if a.engine == e.name]
        if a_e:
            pairs.append((sig.command(a_e[0].name), sig.beta(e.name, "pitch")))
    return pairs, direct


def _eigenvalues(model, ss_ex, st, res: CaseResult) -> None:
    ev_m, ev_e = np.linalg.eigvals(model.ss.A), np.linalg.eigvals(ss_ex.A)
    md = model.modal
    if md.n_body_modes:          # free vehicle: its rigid-body eigenvalues (zero) are matched as a set
        rb_m = rigid_body_eigenvalues(ev_m, md.n_body_modes, md.rigid_tol_hz)
        rb_e = rigid_body_eigenvalues(ev_e, md.n_body_modes, md.rigid_tol_hz)
        res.checks.append(flag_check("V8", f"the free vehicle's {2 * md.n_body_modes} rigid-body eigenvalues are at zero "
                                     f"(below {md.rigid_tol_hz:g} Hz) in both", bool(rb_m.sum() == rb_e.sum() == 2 * md.n_body_modes),
                                     "MASV", "Exudyn linearised",
                                     note=f"largest |lambda|/2pi: MASV {np.abs(ev_m[rb_m]).max(initial=0) / 2 / math.pi:.3g} Hz, "
                                          f"Exudyn {np.abs(ev_e[rb_e]).max(initial=0) / 2 / math.pi:.3g} Hz (a Jordan block split by rounding)"))
        ev_m, ev_e = ev_m[~rb_m], ev_e[~rb_e]
    ev_m = upper_eigenvalues(ev_m, st.eig_max_hz)
    ev_e = upper_eigenvalues(ev_e, st.eig_max_hz * EIG_SEARCH_MARGIN)
    a, b = match_eigenvalues(ev_m, ev_e)
    for k, (za, zb) in enumerate(zip(a, b)):
        res.checks.append(relative_check("V8", f"closed-loop eigenvalue {k + 1} |lambda|/2pi (zeta {damping_ratio(za):.3f} / "
                                         f"{damping_ratio(zb):.3f})", "Hz", abs(za) / 2 / math.pi, "MASV",
                                         abs(zb) / 2 / math.pi, "Exudyn linearised", tol.V8_FREQ_REL))
        res.checks.append(absolute_check("V8", f"closed-loop eigenvalue {k + 1} damping ratio "
                                         f"({abs(za) / 2 / math.pi:.3f} Hz)", "1", damping_ratio(za), "MASV",
                                         damping_ratio(zb), "Exudyn linearised", tol.V8_ZETA_ABS,
                                         note="-Re(lambda)/|lambda|; structural damping C = beta K_struct and gimbal "
                                              "damper D_n in both models"))
    if a.size < ev_m.size:
        res.checks.append(flag_check("V8", f"every MASV eigenvalue below {st.eig_max_hz} Hz has an Exudyn partner",
                                     False, "MASV", "Exudyn linearised"))


def v8(f, res: CaseResult, progress=None, unloaded=None) -> None:
    """V8 on the formulations ``f``; ``unloaded()`` returns the load-free formulations for the
    diagnosis (called only when a check fails and the partition does not explain it)."""
    say = progress or (lambda s: None)
    model, ss_ex, hw, st = f.masv, f.linear.ss, f.hardware, f.settings
    names = hw.actuator_names
    acts = f.actuator_params
    say("V8: closed-loop eigenvalues")
    _eigenvalues(model, ss_ex, st, res)
    freqs = np.geomspace(st.band_hz[0], st.band_hz[1], st.n_freq)
    pairs, direct_pairs = response_pairs(hw)
    first = hw.actuators[0]
    commanded = {sig.command(a.name): a.name for a in hw.actuators}
    ins = sorted({p[0] for p in pairs})
    outs = sorted({p[1] for p in pairs})
    say(f"V8: frequency responses, {len(ins)} inputs x {len(outs)} outputs at {freqs.size} frequencies")
    Hm = frequency_response(model, freqs, ins, outs)
    He = exudyn_response(ss_ex, freqs, ins, outs)
    i0, o0 = ins.index(sig.command(first.name)), outs.index(sig.actuator_signal("x_a", first.name))
    direct = np.abs(Hm[:, o0, i0]).max()
    direct_rows = []
    for i_name, o_name in pairs:
        i, o = ins.index(i_name), outs.index(o_name)
        peak = np.abs(Hm[:, o, i]).max()
        if peak < NO_COUPLING * direct:
            continue          # no coupling path in either model: nothing to compare
        q = f"{o_name}/{i_name}"
        io = (o_name, i_name)
        if o_name.startswith("x_a[") and (i_name, o_name) not in direct_pairs:
            # a cross path: its error against the level of the direct path of the same input
            d_o = outs.index(sig.actuator_signal("x_a", commanded[i_name]))
            level = np.abs(Hm[:, d_o, i]).max()
            err = float(np.abs(He[:, o, i] - Hm[:, o, i]).max() / level)
            res.checks.append(bound_check(
                "V8", f"{q} against the direct path's level", "1", err, "ratio", tol.V8_CROSS_OF_DIRECT,
                "MASV", "Exudyn linearised", signals=io,
                note=(f"max |H_Exudyn - H_MASV| / max |x_a/i_c direct| over {st.band_hz[0]:g}-{st.band_hz[1]:g} Hz: a "
                      f"cross path is measured against the direct path's level, not in relative dB (this coupling "
                      f"peaks {20 * np.log10(peak / level):.1f} dB relative to the direct stroke response)")))
            continue
        db, deg, npts = response_differences(Hm[:, o, i], He[:, o, i], tol.V8_DYNAMIC_RANGE_DB)
        if (i_name, o_name) in direct_pairs:
            direct_rows.append(direct_path_row(freqs, Hm[:, o, i], He[:, o, i], q))
        note = (f"{npts} of {freqs.size} frequencies {st.band_hz[0]:g}-{st.band_hz[1]:g} Hz within "
                f"{tol.V8_DYNAMIC_RANGE_DB:g} dB of the peak")
        res.checks.append(bound_check("V8", f"{q} magnitude", "dB", db, "dB", tol.V8_MAG_DB, "MASV", "Exudyn linearised",
                                      note=note, signals=io))
        res.checks.append(bound_check("V8", f"{q} phase", "deg", deg, "deg", tol.V8_PHASE_DEG, "MASV", "Exudyn linearised",
                                      note=note, signals=io))
    _direct_paths(direct_rows, st, res)
    _diagnosis(f, freqs, ins, outs, He, res, unloaded, say)
    _response_figures(hw, freqs, ins, outs, Hm, He, res)
    say(f"V8: loop breaks of {len(names)} actuators (Exudyn loop of {names[0]} at {LOOP_BREAK_GRID[2]} frequencies)")
    fl = np.geomspace(*LOOP_BREAK_GRID)
    rows, loops, margins = [], {}, {}
    breaks = LoopBreaks(model)      # every actuator's margins from one grid (loop_break_margins' values to 1e-13)
    for j, name in enumerate(names):
        mg = breaks.margins(j)
        rows.append([name, mg.gain_margin_db, mg.phase_crossover_hz, mg.phase_margin_deg, mg.gain_crossover_hz])
        if j == 0:       # the Nichols overlay: the Exudyn loop of the first actuator (a dense solve per frequency)
            loops = {f"MASV {name}": loop_break_response(model, j, fl),
                     f"Exudyn {name}": exudyn_loop_break(ss_ex, name, acts[name], fl)}
            margins = {f"MASV {name}": mg}
    res.tables["margins"] = {"columns": ["actuator", "gain margin dB", "at Hz", "phase margin deg", "at Hz"], "rows": rows}
    margin_findings(rows, res)
    res.add_figure("nichols", plots.nichols(loops, f"servo loop break {names[0]} (other loops closed)", margins, fl,
                                            caption=f"V8: Nichols chart of the servo loop of {names[0]} opened at its "
                                                    f"valve torque summing junction, every other loop closed: MASV "
                                                    f"(solid) and Exudyn linearised (dashed), dots at 1-2-5 Hz; "
                                                    f"square: MASV's gain margin at the phase crossover, diamond: its "
                                                    f"phase margin at the gain crossover (the margins table); red "
                                                    f"cross: the critical point -1"), "V8")


def direct_path_row(freqs, H_masv, H_exudyn, label) -> list:
    """One row of the ``direct_paths`` table: the largest magnitude (dB) and phase (deg) difference of
    Exudyn against MASV where ``|H_MASV|`` is within ``V8_DYNAMIC_RANGE_DB`` of its peak (the
    quantity of the response target), and the frequencies where each occurs."""
    mag = np.abs(H_masv)
    keep = mag >= mag.max() * 10 ** (-tol.V8_DYNAMIC_RANGE_DB / 20)
    db = np.where(keep, np.abs(20 * np.log10(np.abs(H_exudyn) / np.where(keep, mag, 1.0))), -np.inf)
    deg = np.where(keep, np.abs(np.degrees(np.angle(H_exudyn / np.where(keep, H_masv, 1.0)))), -np.inf)
    return [label, float(db.max()), float(freqs[np.argmax(db)]), float(deg.max()), float(freqs[np.argmax(deg)])]


def _direct_paths(rows, st, res: CaseResult) -> None:
    """The direct paths' agreement as a table and one summary line (the 0.2 dB / 1 deg target
    is V8's tolerance, :data:`verification.tolerances.V8_MAG_DB`)."""
    if not rows:
        return
    res.tables["direct_paths"] = {"columns": ["direct path x_a/i_c", f"max |dB| within {tol.V8_DYNAMIC_RANGE_DB:g} dB of peak",
                                              "at Hz", "max |deg|", "at Hz"], "rows": rows}
    w_db = max(rows, key=lambda r: r[1])
    w_deg = max(rows, key=lambda r: r[3])
    res.add_finding(f"direct stroke responses, Exudyn against MASV at f_c = {st.cutoff_hz:g} Hz: largest magnitude difference "
                    f"{w_db[1]:.3f} dB ({w_db[0]} at {w_db[2]:.2f} Hz), largest phase difference {w_deg[3]:.2f} deg "
                    f"({w_deg[0]} at {w_deg[4]:.2f} Hz), where within {tol.V8_DYNAMIC_RANGE_DB:g} dB of the peak "
                    f"(tolerance {tol.V8_MAG_DB:g} dB / {tol.V8_PHASE_DEG:g} deg; table direct_paths)", "info", "V8")


def _response_figures(hw, freqs, ins, outs, Hm, He, res: CaseResult) -> None:
    """Overlays (Bode) and differences against frequency, each in the metric V8 bounds it by."""
    first = hw.actuators[0]
    i0 = ins.index(sig.command(first.name))
    o0 = outs.index(sig.actuator_signal("x_a", first.name))
    res.add_figure("bode_x_a", plots.bode(freqs, {"MASV": Hm[:, o0, i0], "Exudyn": He[:, o0, i0]},
                                          f"x_a/i_c [{first.name}]", "m/A",
                                          caption=f"V8: the direct stroke response x_a/i_c of {first.name}, MASV "
                                                  f"(solid) and the Exudyn linearisation (dashed); their difference "
                                                  f"is the V8 error figure's"), "V8")
    err = {f"x_a[{first.name}]/i_c[{first.name}]": (Hm[:, o0, i0], He[:, o0, i0])}
    cross = {}
    eb = sig.beta(first.engine, "pitch")
    if eb in outs:
        ob = outs.index(eb)
        res.add_figure("bode_beta", plots.bode(freqs, {"MASV": Hm[:, ob, i0], "Exudyn": He[:, ob, i0]},
                                               f"beta_pitch[{first.engine}]/i_c[{first.name}]", "rad/A",
                                               caption=f"V8: the pitch angle of engine {first.engine} per command of "
                                                       f"{first.name}, MASV (solid) and Exudyn linearised (dashed)"),
                       "V8")
        err[f"{eb}/i_c[{first.name}]"] = (Hm[:, ob, i0], He[:, ob, i0])
    level = float(np.abs(Hm[:, o0, i0]).max())
    if len(hw.actuators) > 1:
        other = hw.actuators[1].name
        oc = outs.index(sig.actuator_signal("x_a", other))
        fig = plots.bode(freqs, {"MASV": Hm[:, oc, i0], "Exudyn": He[:, oc, i0]},
                         f"cross-coupling x_a[{other}]/i_c[{first.name}]", "m/A",
                         caption=f"V8: cross-coupling, the stroke of {other} per command of {first.name}, MASV (solid) "
                                 f"and Exudyn linearised (dashed).  V8 judges it against the direct path's level: the "
                                 f"dotted red line is its tolerance, {tol.V8_CROSS_OF_DIRECT:g} of the peak of "
                                 f"x_a/i_c [{first.name}]; a difference between the curves well below that line is "
                                 f"within it (error figure, bottom panel)")
        fig.axes[0].axhline(20 * np.log10(tol.V8_CROSS_OF_DIRECT * level), color="r", ls=":", lw=1,
                            label=f"V8 tolerance: {tol.V8_CROSS_OF_DIRECT:g} x direct peak")
        fig.axes[0].legend(fontsize="small")
        res.add_figure("bode_cross", fig, "V8")
    for a in hw.actuators[1:1 + N_CROSS_PATHS]:           # every cross path V8 judges, in its metric
        oc = outs.index(sig.actuator_signal("x_a", a.name))
        if np.abs(Hm[:, oc, i0]).max() >= NO_COUPLING * level:
            cross[f"x_a[{a.name}]/i_c[{first.name}]"] = (Hm[:, oc, i0], He[:, oc, i0], level)
    res.add_figure("v8_errors", figures.response_errors(
        freqs, err, tol.V8_MAG_DB, tol.V8_PHASE_DEG, tol.V8_DYNAMIC_RANGE_DB,
        "V8: Exudyn against MASV, in the metric of each check", cross=cross, tol_cross=tol.V8_CROSS_OF_DIRECT), "V8")


def _diagnosis(f, freqs, ins, outs, He, res: CaseResult, unloaded, say) -> None:
    """For each failing V8 response check, say whether the static partition is the cause: the same
    comparison with every computed mode dynamic (only the exact residual static).  The static
    condensation neglects gravity and thrust on the static modes (paper Section 4, SPEC 4.2), so a
    difference that vanishes here is the partition's, one that stays is elsewhere (e.g. the
    linearisation point: Exudyn linearises about the loaded equilibrium, MASV about the undeformed
    geometry)."""
    from ..formulations import all_modes_dynamic

    failing = [c for c in res.checks if c.id == "V8" and not c.passed and c.unit == "dB" and len(c.signals) == 2]
    if not failing:
        return
    say(f"V8: diagnosing {len(failing)} failing response check(s)")
    model = f.masv
    Hf = frequency_response(all_modes_dynamic(f), freqs, ins, outs)
    H0 = None
    for c in failing:
        o_name, i_name = c.signals
        i, o = ins.index(i_name), outs.index(o_name)
        db, deg, _ = response_differences(Hf[:, o, i], He[:, o, i], tol.V8_DYNAMIC_RANGE_DB)
        msg = (f"V8 {o_name}/{i_name}: {c.error:.2f} dB with f_c = {model.cutoff_hz:g} Hz; with every computed mode "
               f"dynamic ({model.modal.n_modes} modes, residual static) {db:.2f} dB / {deg:.2f} deg")
        if db <= tol.V8_MAG_DB:
            msg += (": the quasi-static treatment of the modes above f_c (inertia, gimbal springs, gravity and thrust"
                    + (f", and the structural damping, whose loss factor beta omega is {2 * f.damping.spec.zeta:.2g} at "
                       f"{f.damping.f_ref_hz:.3g} Hz on every static mode" if f.damping is not None and f.damping.beta > 0
                       else "") + " neglected) is the cause")
        elif unloaded is not None:
            if H0 is None:
                say("V8: diagnosis with gravity and thrust switched off (Exudyn rebuilt and linearised)")
                f0 = unloaded()
                H0 = (frequency_response(f0.masv, freqs, ins, outs), exudyn_response(f0.linear.ss, freqs, ins, outs))
            db0, deg0, _ = response_differences(H0[0][:, o, i], H0[1][:, o, i], tol.V8_DYNAMIC_RANGE_DB)
            msg += (f"; with gravity and thrust switched off in both models {db0:.2f} dB / {deg0:.2f} deg"
                    + (": the loads are the cause (Exudyn linearises about the loaded equilibrium, MASV about the "
                       "undeformed geometry with only the load terms of SPEC 4.2)" if db0 <= tol.V8_MAG_DB else
                       ": the cause is elsewhere"))
        res.add_finding(msg, "info", "V8")
