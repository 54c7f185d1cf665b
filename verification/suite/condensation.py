"""What the modelling choices cost, reported beside V8 (informational).

* **Preload effect**: the Exudyn model linearised about its loaded static equilibrium (gravity sag,
  thrust deflection) against the same model linearised at the reference configuration with the
  equilibrium's preload (what V8 compares with MASV, ``multibody.linearize``): the largest change
  of each V8 response.  It is linear in the loads (the deformation, the actuators' preload) and
  no formulation error: MASV and Exudyn are compared at the same point, this says how much the
  point matters.
* **Static condensation**: MASV with the loaded condensation (SPEC 4.5), with the paper's
  (Eqs. 52-61) and with every computed mode dynamic (the reference of both), per V8 path and per
  pendulum frequency: what the paper's simplification costs.  With structural damping the static
  modes are Kelvin-Voigt (damped, :mod:`masv.model`, beyond the paper) in all of them, and the
  paper's fully quasi-static form (undamped static modes, Eqs. 52-61 as printed) is a column of
  its own.
"""
from __future__ import annotations

import numpy as np

from masv.analysis import pendulum_modes
from masv.frequency import frequency_response

from .. import tolerances as tol
from ..checks import CaseResult
from ..compare import response_differences
from .closed_loop import exudyn_response, response_pairs


def _grid(st) -> np.ndarray:
    return np.geomspace(st.band_hz[0], st.band_hz[1], st.n_freq)


def preload_effect(f, res: CaseResult) -> None:
    """Table ``preload_effect``: per V8 path, the largest magnitude (dB) and phase (deg) change
    between the loaded-equilibrium and the reference linearisation of Exudyn, where the reference
    response is within ``V8_DYNAMIC_RANGE_DB`` of its peak, and the largest change over the peak of
    the direct stroke response of the same command for the strokes (V8's metric of a cross path).  The finding
    states each path in V8's metric and is a warning when one exceeds V8's tolerance."""
    if f.linear is None or f.linear.ss_equilibrium is None:
        return
    freqs = _grid(f.settings)
    pairs, direct = response_pairs(f.hardware)
    ins, outs = sorted({p[0] for p in pairs}), sorted({p[1] for p in pairs})
    H_ref = exudyn_response(f.linear.ss, freqs, ins, outs)
    H_eq = exudyn_response(f.linear.ss_equilibrium, freqs, ins, outs)
    direct_of = {i_name: outs.index(o_name) for i_name, o_name in direct}
    rows, cross = [], []
    for i_name, o_name in pairs:
        i, o = ins.index(i_name), outs.index(o_name)
        if not np.any(np.abs(H_ref[:, o, i]) > 0):
            continue
        db, deg, _ = response_differences(H_ref[:, o, i], H_eq[:, o, i], tol.V8_DYNAMIC_RANGE_DB)
        # a stroke's change over the direct stroke's peak (same unit, m/A); a gimbal angle has no such ratio
        of_direct = (float(np.abs(H_eq[:, o, i] - H_ref[:, o, i]).max() / np.abs(H_ref[:, direct_of[i_name], i]).max())
                     if o_name.startswith("x_a[") else "-")
        rows.append([f"{o_name}/{i_name}", float(db), float(deg), of_direct])
        if o_name.startswith("x_a[") and (i_name, o_name) not in direct:
            cross.append(rows[-1])
    res.tables["preload_effect"] = {
        "columns": ["V8 path (Exudyn)", "largest magnitude change, dB", "largest phase change, deg",
                    "largest stroke change / direct stroke peak"], "rows": rows}
    if rows:
        _preload_finding([r for r in rows if r not in cross], cross, res)


def _preload_finding(rows, cross, res: CaseResult) -> None:
    """The preload effect in V8's metric of each path; a warning when one exceeds V8's tolerance."""
    parts, big = [], False
    if rows:
        w, w_deg = max(rows, key=lambda r: r[1]), max(rows, key=lambda r: r[2])
        big |= w[1] > tol.V8_MAG_DB or w_deg[2] > tol.V8_PHASE_DEG
        parts.append(f"direct strokes and gimbal angles by at most {w[1]:.3g} dB ({w[0]}) and {w_deg[2]:.3g} deg "
                     f"({w_deg[0]}) against V8's {tol.V8_MAG_DB:g} dB / {tol.V8_PHASE_DEG:g} deg")
    if cross:
        c = max(cross, key=lambda r: r[3])
        c_db = max(cross, key=lambda r: r[1])
        big |= c[3] > tol.V8_CROSS_OF_DIRECT
        parts.append(f"cross-coupling strokes by at most {c[3]:.3g} of the direct level ({c[0]}) against V8's "
                     f"{tol.V8_CROSS_OF_DIRECT:g} (in relative dB up to {c_db[1]:.3g} dB / {c_db[2]:.3g} deg on "
                     f"{c_db[0]}, a coupling far below the direct response: not V8's metric)")
    what = "not a check, larger than V8's tolerance" if big else "not a check, within V8's tolerance"
    res.add_finding(f"preload effect ({what}): linearising Exudyn about the loaded equilibrium instead of the reference "
                    f"configuration changes the " + "; ".join(parts) + "; V8 compares both models at the reference "
                    "configuration with the loads' stiffness (SPEC 4.2), table preload_effect",
                    "warning" if big else "info", "V8")


def largest_static_share(modal, partition):
    """``(mode index, Hz, share, actuator)`` of the static mode carrying the largest share of one
    actuator's structural compliance ``gamma_kj^2 / omega_k^2`` over ``sum_elastic + R_res,jj``, or
    None when the static set is empty.  Quasi-static, a mode loses its inertia, about
    ``(f / f_k)^2`` of its share at frequency ``f``: on a lightly damped load resonance a share of
    20-40 % at 200-240 Hz is enough for 0.25-0.34 dB on the direct strokes near 10 Hz."""
    sta = np.asarray(partition.static)
    if not sta.size:
        return None
    el = np.arange(modal.n_modes) >= modal.n_rigid
    c = modal.gamma ** 2 / np.where(el, modal.omega, np.inf)[:, None] ** 2          # (K, m), 0 on rigid modes
    total = c.sum(0) + (np.diag(modal.R_res) if modal.R_res is not None else 0.0)
    share = c[sta] / np.where(total > 0, total, np.inf)
    k, j = np.unravel_index(int(np.argmax(share)), share.shape)
    return int(sta[k]), float(modal.frequencies_hz[sta[k]]), float(share[k, j]), modal.actuator_names[j]


def condensation_cost(f, res: CaseResult, f_fem=None) -> None:
    """Tables ``condensation_responses`` (per V8 path: loaded and paper condensation against the
    all-dynamic MASV model, dB) and ``condensation_pendulum`` (per pendulum mode, Hz; the full FEM
    with the actuators as springs when ``f_fem`` is given)."""
    from ..formulations import all_modes_dynamic, build_masv_model

    st = f.settings
    models = {c: build_masv_model(f.modal, f.hardware, st, condensation=c) for c in ("loaded", "paper")}
    kv = f.masv.kelvin_voigt
    if kv:       # the paper as printed: static modes quasi-static AND unloaded
        models["paper, quasi-static"] = build_masv_model(f.modal, f.hardware, st, condensation="paper", damped_static=False)
    names = tuple(models)
    full = all_modes_dynamic(f)
    freqs = _grid(st)
    pairs, _ = response_pairs(f.hardware)
    ins, outs = sorted({p[0] for p in pairs}), sorted({p[1] for p in pairs})
    H_full = frequency_response(full, freqs, ins, outs)
    H = {c: frequency_response(m, freqs, ins, outs) for c, m in models.items()}
    H_ex = exudyn_response(f.linear.ss, freqs, ins, outs) if f.linear is not None else None
    rows = []
    for i_name, o_name in pairs:
        i, o = ins.index(i_name), outs.index(o_name)
        if not np.any(np.abs(H_full[:, o, i]) > 0):
            continue
        row = [f"{o_name}/{i_name}"]
        for c in names:
            row.append(float(response_differences(H_full[:, o, i], H[c][:, o, i], tol.V8_DYNAMIC_RANGE_DB)[0]))
        if H_ex is not None:
            for c in names:
                row.append(float(response_differences(H[c][:, o, i], H_ex[:, o, i], tol.V8_DYNAMIC_RANGE_DB)[0]))
        rows.append(row)
    cols = ["V8 path"] + [f"{c} vs all-dynamic, dB" for c in names]
    if H_ex is not None:
        cols += [f"{c} vs Exudyn, dB" for c in names]
    res.tables["condensation_responses"] = {"columns": cols, "rows": rows}
    n = f.modal.n_gimbal_modes
    fp = {c: pendulum_modes(m, n).frequencies_hz for c, m in models.items() if c in ("loaded", "paper")}
    fp["all"] = pendulum_modes(full, n).frequencies_hz
    prow = []
    for k in range(n):
        r = [f"pendulum mode {k + 1}", float(fp["all"][k]), float(fp["loaded"][k]), float(fp["paper"][k])]
        if f_fem is not None and k < len(f_fem):
            r.append(float(f_fem[k]))
        prow.append(r)
    pcols = ["mode", "all-dynamic MASV, Hz", "loaded condensation, Hz", "paper condensation, Hz"]
    if f_fem is not None:
        pcols.append("full FEM (actuators as springs), Hz")
    res.tables["condensation_pendulum"] = {"columns": pcols, "rows": prow}
    if rows:
        wl, wp = max(r[1] for r in rows), max(r[2] for r in rows)
        used = f.masv.condensation
        res.add_finding(f"static condensation at f_c = {st.cutoff_hz:g} Hz (informational): against MASV with every "
                        f"computed mode dynamic, the loaded condensation (SPEC 4.5) differs by at most {wl:.3g} dB on "
                        f"the V8 paths, the paper's (Eqs. 52-61) by {wp:.3g} dB"
                        + (f", the paper's with quasi-static (undamped) static modes by {max(r[3] for r in rows):.3g} dB"
                           if kv else "")
                        + _share_note(f)
                        + f"; this run uses the {used} condensation"
                        + (" with Kelvin-Voigt (damped) static modes, beyond the paper" if kv else "")
                        + " (tables condensation_responses, condensation_pendulum)", "info", "V8")


def _share_note(f) -> str:
    big = largest_static_share(f.modal, f.masv.partition)
    if big is None:
        return ""
    k, hz, share, name = big
    return (f"; the static mode with the largest share of an actuator's structural compliance is mode {k + 1} "
            f"({hz:.1f} Hz, {share:.1%} of {name}'s), whose inertia the quasi-static condensation drops")
