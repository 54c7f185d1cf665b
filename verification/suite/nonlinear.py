"""V12: the apparent load resonance against command amplitude, MASV describing functions against Exudyn.

Per command amplitude, a Green-Run-like *stepped sine* on one actuator of the Exudyn model *with
the case's nonlinear options* (:class:`fem_models.hardware.nonlinear.Nonlinear`): back-to-back
sine dwells at ``DWELL["points"]`` frequencies spread over ±20 % of the linear notch
(:func:`verification.identify.dwell_test`: settling cycles, then whole measured cycles, the
steady-state first harmonic of ``x_a / i_c`` and of the element motions).  The identified notch is
the zero pair fitted through the dwell points (:func:`verification.identify.notch_from_points`).
The prediction is the same test done by MASV with the describing-function equivalents
(:mod:`verification.describing_model`) at *each dwell's own* response amplitudes (gimbal angle
``theta_k``, load-path deflection ``d_k``, about the static preload deflection), point by point,
fitted the same way.  Tolerance ``tolerances.V12_REL``.

Why dwells, not swept sines: a describing function is a steady-state first-harmonic balance at one
amplitude.  The H1 estimate of a fast sweep (the first version of V12: 1 s sweeps 2-30 Hz cross
the ±15 % around the notch in about one cycle) is an average linearisation over the whole record,
whose amplitude changes by 5x along the sweep and never reaches steady state: with friction at
5e-5 A it put the notch at 9.09 Hz where steady-state dwells find 9.62 Hz and the describing
function 9.53 Hz (single-engine ``--quick``, 1 kN m friction).  The identification, not the
describing function, was at fault there.

Limits (stated with every check, SPEC V12; ``tolerances.V12_*``): describing functions are poor
where the response is far from sinusoidal: deflection amplitudes within ``V12_DEADBAND_RATIO``
deadband half widths, friction in stick-slip (Coulomb torque above ``V12_STICK_RATIO`` of the
actuator's torque at the notch), a load spring with ``|k_3| d^2`` above ``V12_CUBIC_RATIO``
of ``K_ac``, and friction with the bearing on where ``c_eq w / K_b`` exceeds
``V12_BEARING_FRICTION_RATIO`` when MASV has no gimbal block node (Exudyn's friction acts on the
gimbal block, before the bearing; without the node MASV puts the equivalent damper on the engine;
the node, :func:`verification.describing_model.with_block`, holds in every structurally damped case).  Such points are still compared
and reported with a finding ("outside the describing-function range"), with their error.

Resolution: 9 dwells 5 % apart, fitted by a zero pair (4 parameters) through all 9 points; on the
linear model the fitted notch agrees with the linearisation's to about 0.1 % (single-engine).
Cost: ``DWELL`` takes ``(first_settle + 9 (settle + measure) - settle)`` cycles of the notch
frequency, about 9 simulated s at 10 Hz.
"""
from __future__ import annotations

import dataclasses
import math
import time

import numpy as np
from matplotlib.figure import Figure

from fem_models.hardware import gimbal_torque_arm
from fem_models.hardware.nonlinear import Nonlinear
from masv.plots import captioned
from masv.validation import ValidationError

from .. import tolerances as tol
from ..checks import CaseResult, relative_check
from ..describing_model import (
    block_node_holds,
    equivalent_damping,
    predicted_dwell_response,
    predicted_notch_hz,
)
from ..formulations import eigenmode_modal
from ..identify import dwell_test, notch_from_points

#: Default test programme: command amplitudes (A) and the stepped sine.
AMPLITUDES_A = (5e-5, 2e-4, 8e-4)
DWELL = {"points": 9, "span": 0.2, "settle_cycles": 6, "measure_cycles": 4, "first_settle_cycles": 10,
         "steps_per_period": 100}


def linear_notch_hz(f, hardware, actuator: str, band_hz=(1.0, 40.0)) -> float:
    """MASV notch of ``hardware`` with its amplitude-independent elements only (the bearing; no
    friction, no deadband, no cubic spring): the centre of the dwell frequencies, Hz."""
    hw = dataclasses.replace(hardware, nonlinear=Nonlinear(bearing=hardware.nonlinear.bearing))
    return predicted_notch_hz(eigenmode_modal(f), hw, f.settings, actuator, 1.0, 1.0, 1.0, band_hz=band_hz)


def dwell_frequencies(f_centre: float, dwell: dict) -> np.ndarray:
    """The dwell frequencies: ``points`` equally spaced over ``f_centre (1 ± span)``, Hz."""
    return f_centre * np.linspace(1 - dwell["span"], 1 + dwell["span"], dwell["points"])


def static_deflection(sim, actuator: str) -> float:
    """Load-path deflection ``x_i - x_a`` at the static equilibrium (the first sample), m."""
    return float(np.asarray(sim.x_i[actuator])[0] - np.asarray(sim.x_a[actuator])[0])


def outside_range(hw, actuator, theta: float, d: float, omega: float | None = None,
                  block_node: bool = False) -> list[str]:
    """Reasons the describing functions are poor at these amplitudes (module docstring; ``omega``
    the notch's rad/s, for the friction-behind-the-bearing limit, which ``block_node`` (MASV has the
    gimbal block, :func:`verification.describing_model.block_node_holds`) lifts)."""
    nl, out = hw.nonlinear, []
    if nl.deadband is not None and d < tol.V12_DEADBAND_RATIO * nl.deadband.half_width:
        out.append(f"deflection {d:.3g} m within {tol.V12_DEADBAND_RATIO:g} deadband half widths "
                   f"({nl.deadband.half_width:.3g} m)")
    if nl.friction is not None:
        r = float(np.linalg.norm(gimbal_torque_arm(hw.engine(actuator.engine), actuator)))
        T_act = actuator.params.K_ac * r * r * theta
        if nl.friction.coulomb_torque > tol.V12_STICK_RATIO * T_act:
            out.append(f"friction torque {nl.friction.coulomb_torque:.3g} N m above {tol.V12_STICK_RATIO:.0%} of the "
                       f"actuator torque at the notch ({T_act:.3g} N m): stick-slip")
    if nl.load_spring is not None and abs(nl.load_spring.cubic) * d * d > tol.V12_CUBIC_RATIO * actuator.params.K_ac:
        out.append(f"cubic load spring beyond {tol.V12_CUBIC_RATIO:.0%} of K_ac")
    if nl.friction is not None and nl.bearing is not None and omega and not block_node:
        r = equivalent_damping(hw, theta, omega) * omega / nl.bearing.stiffness
        if r > tol.V12_BEARING_FRICTION_RATIO:
            out.append(f"friction on the gimbal block behind the bearing (Exudyn) against a gimbal damper on the "
                       f"engine (MASV): c_eq w / K_b = {r:.2g} above {tol.V12_BEARING_FRICTION_RATIO:g}")
    return out


def run(f, hardware, amplitudes=AMPLITUDES_A, actuator: str | None = None, dwell: dict | None = None,
        band_hz=(1.0, 40.0), progress=None, exudyn_model=None, on_row=None) -> list[dict]:
    """The V12 programme on ``hardware`` (``f``'s mesh, modal data and settings): one row per amplitude.

    ``exudyn_model``: an already built Exudyn model of ``hardware`` (it is reset to the static
    equilibrium by every simulation, so a row does not depend on the amplitudes simulated before
    it).  ``on_row(row)`` is called as each amplitude's row is complete (it may add to the row)."""
    from multibody.exudyn_model import build_exudyn_model

    say = progress or (lambda s: None)
    dwell = dict(DWELL, **(dwell or {}))
    act = next(a for a in hardware.actuators if a.name == (actuator or hardware.actuators[0].name))
    st = f.settings
    from ..formulations import exudyn_damping

    # the linear structure body where it applies (clamped RBE2, multibody.linear_body): the Green Run
    # elements attach to it as to the FFRF body (5e-7 of peak apart, tests/test_linear_body.py), and
    # the stepped sine runs several times faster
    ex = exudyn_model or build_exudyn_model(f.mesh, hardware, n_modes=st.cb_modes, static_modes=st.static_modes,
                                            progress=progress, structure_body="auto", **exudyn_damping(f.damping))
    fc = linear_notch_hz(f, hardware, act.name, band_hz)
    modal = eigenmode_modal(f)                 # the describing model's block node is built on eigenmodes
    freqs = dwell_frequencies(fc, dwell)
    h = 1.0 / (dwell["steps_per_period"] * freqs[-1])
    rows = []
    for amp in amplitudes:
        t0 = time.perf_counter()
        say(f"V12 {hardware.name}: stepped sine at {amp:g} A, {freqs.size} dwells {freqs[0]:.3g}-{freqs[-1]:.3g} Hz")
        dw, sim = dwell_test(ex, act.name, act.engine, amp, freqs, h, settle_cycles=dwell["settle_cycles"],
                             measure_cycles=dwell["measure_cycles"], first_settle_cycles=dwell["first_settle_cycles"],
                             progress=progress)
        bias = {a.name: static_deflection(sim, a.name) for a in hardware.actuators}
        pred_H = predicted_dwell_response(modal, hardware, st, act.name, freqs, dw.theta, dw.deflection, bias)
        row = {"amplitude_A": amp, "actuator": act.name, "linear_notch_hz": fc,
               "preload_deflection_m": bias[act.name], "max_distortion": float(np.max(dw.distortion)),
               "max_drift": float(np.max(dw.drift)), "sim_s": float(sim.time[-1]),
               "exudyn_structure_body": ex.metadata.get("structure_body"),
               "dwells": {"freq_hz": freqs.tolist(), "exudyn_abs": np.abs(dw.H).tolist(),
                          "masv_df_abs": np.abs(pred_H).tolist(), "theta_rad": dw.theta.tolist(),
                          "deflection_m": dw.deflection.tolist()}}
        try:
            n, p = notch_from_points(freqs, dw.H), notch_from_points(freqs, pred_H)
            k = int(np.argmin(np.abs(freqs - n.freq_hz)))
            row.update(exudyn_notch_hz=n.freq_hz, exudyn_zeta=n.zeta, masv_df_notch_hz=p.freq_hz, masv_df_zeta=p.zeta,
                       theta_rad=float(dw.theta[k]), deflection_m=float(dw.deflection[k]),
                       outside=outside_range(hardware, act, float(dw.theta[k]), float(dw.deflection[k]),
                                             2 * math.pi * n.freq_hz, block_node_holds(modal, hardware, st)))
        except ValidationError as exc:                # the notch left the dwell band: say so, no number
            row.update(exudyn_notch_hz=math.nan, exudyn_zeta=math.nan, masv_df_notch_hz=math.nan,
                       masv_df_zeta=math.nan, theta_rad=math.nan, deflection_m=math.nan,
                       outside=[f"no notch inside the dwell band: {exc}"])
        row["wall_s"] = time.perf_counter() - t0
        say(f"V12 {hardware.name} at {amp:g} A: Exudyn notch {row['exudyn_notch_hz']:.4f} Hz, MASV DF "
            f"{row['masv_df_notch_hz']:.4f} Hz ({row['wall_s']:.0f} s wall)")
        if on_row is not None:
            on_row(row)
        rows.append(row)
    return rows


TABLE_COLUMNS = ["amplitude A", "Exudyn notch Hz", "MASV DF notch Hz", "error", "theta rad", "deflection m",
                 "Exudyn zeta", "MASV DF zeta", "max distortion", "simulated s", "wall s"]


def record(res: CaseResult, rows: list[dict], label: str = "") -> None:
    """The V12 checks of ``rows`` (one per amplitude), their findings and the table, into ``res``."""
    tag = f" ({label})" if label else ""
    for r in rows:
        note = (f"stepped sine, {len(r['dwells']['freq_hz'])} dwells; theta {r['theta_rad']:.3g} rad, deflection "
                f"{r['deflection_m']:.3g} m at the notch; zeta {r['exudyn_zeta']:.3g} (Exudyn) / {r['masv_df_zeta']:.3g} "
                f"(MASV DF); {r['wall_s']:.0f} s wall")
        res.checks.append(relative_check("V12", f"apparent notch at {r['amplitude_A']:g} A on {r['actuator']}{tag}", "Hz",
                                         r["exudyn_notch_hz"], "Exudyn time simulation (stepped sine)",
                                         r["masv_df_notch_hz"], "MASV describing functions", tol.V12_REL, note))
        if r["outside"]:
            err = abs(r["masv_df_notch_hz"] / r["exudyn_notch_hz"] - 1)
            res.add_finding(f"V12{tag} at {r['amplitude_A']:g} A: outside the describing-function range "
                            f"(error there {err:.2%} against {tol.V12_REL:.0%}): " + "; ".join(r["outside"]),
                            "info", "V12")
    res.tables["V12 notch against amplitude"] = {
        "columns": TABLE_COLUMNS,
        "rows": [[r["amplitude_A"], r["exudyn_notch_hz"], r["masv_df_notch_hz"],
                  abs(r["masv_df_notch_hz"] / r["exudyn_notch_hz"] - 1), r["theta_rad"], r["deflection_m"],
                  r["exudyn_zeta"], r["masv_df_zeta"], r["max_distortion"], r["sim_s"], r["wall_s"]] for r in rows]}


def v12(f, res: CaseResult, amplitudes=AMPLITUDES_A, progress=None, **kw) -> list[dict]:
    """Append the V12 checks (one per amplitude), a table and the notch-against-amplitude figure."""
    rows = run(f, f.hardware, amplitudes, progress=progress, **kw)
    record(res, rows)
    res.add_figure("notch_vs_amplitude", captioned(
        notch_figure({f.hardware.name: rows}),
        "V12: the apparent piston notch (the stepped sine's identified |x_a/i_c| minimum) against the command "
        "amplitude, the Exudyn nonlinear simulation (markers) and MASV with describing functions (line); V12 bounds "
        "their relative difference per amplitude (table above)"), "V12")
    return rows


def notch_figure(series: dict) -> Figure:
    """Apparent notch frequency against command amplitude: ``{label: rows}`` (Exudyn markers, MASV lines)."""
    fig = Figure(figsize=(7, 4.5), layout="constrained")
    ax = fig.subplots()
    for k, (label, rows) in enumerate(series.items()):
        a = [r["amplitude_A"] for r in rows]
        c = f"C{k}"
        ax.semilogx(a, [r["exudyn_notch_hz"] for r in rows], "o", color=c, label=f"{label}: Exudyn (identified)")
        ax.semilogx(a, [r["masv_df_notch_hz"] for r in rows], "-", color=c, label=f"{label}: MASV describing fn")
    ax.set_xlabel("command amplitude, A")
    ax.set_ylabel("apparent load-resonance notch, Hz")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    return fig
