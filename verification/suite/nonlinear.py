"""V12: the apparent load resonance against command amplitude, MASV describing functions against Exudyn.

Per command amplitude, a Green-Run-like swept sine (``repeats`` logarithmic sweeps ``f0 -> f1`` of
``duration`` s each, the first discarded as transient) on one actuator of the Exudyn model *with
the case's nonlinear options* (:class:`fem_models.hardware.nonlinear.Nonlinear`); the H1 estimate
of ``x_a / i_c`` (:mod:`verification.identify`) gives the identified notch.  The response
amplitudes at the notch (gimbal angle ``theta`` and load-path deflection ``d``: the largest
excursions while the sweep's instantaneous frequency is within ±15 % of the notch, last sweep)
enter the describing functions (:mod:`verification.describing_model`), about the static load-path
deflection (gravity/thrust preload, which can hold a deadband closed), and MASV's notch at those
amplitudes is the prediction.  Tolerance ``tolerances.V12_REL``.

Limits (stated with every check, SPEC V12): describing functions are first-harmonic balances.  They
are poor where the response is far from sinusoidal: deflection amplitudes within about 3 deadband
half widths (``d < 3 b``), friction in stick-slip (friction torque above ~30 % of the actuator's
torque at the notch, ``T_c > 0.3 K_ac r^2 theta``), and a load spring with ``|k_3| d^2 > 0.3
K_ac``.  Such points are reported with a finding ("outside the describing-function range") and
still compared.  A sweep is not a dwell: the amplitudes change along the sweep, so the equivalent
elements are those at the notch crossing.

Cost: Exudyn runs at roughly 1 simulated s per wall s on the single-engine case at ``h = 1e-3`` s
(more under load); one amplitude costs ``repeats * duration`` simulated seconds.
"""
from __future__ import annotations

import math
import time

import numpy as np
from matplotlib.figure import Figure

from fem_models.hardware import gimbal_torque_arm

from .. import tolerances as tol
from ..checks import CaseResult, relative_check
from ..describing_model import predicted_notch_hz
from ..identify import notch, swept_sine_test

#: Default test programme (single-engine scale: notch near 10 Hz).
AMPLITUDES_A = (5e-5, 2e-4, 8e-4)
SWEEP = {"f0_hz": 2.0, "f1_hz": 30.0, "duration": 1.0, "h": 1e-3, "repeats": 3}


def notch_amplitudes(sim, actuator: str, engine: str, f_notch: float, sweep: dict) -> tuple[float, float]:
    """``(theta, d)``: gimbal-angle and load-path-deflection excursions around the notch crossing
    of the last sweep (module docstring).  The static deflection (preload) is
    :func:`static_deflection`."""
    f0, f1, T = sweep["f0_hz"], sweep["f1_hz"], sweep["duration"]
    t = np.asarray(sim.time)
    t_last = t[-1] - T
    tau = t - t_last
    fi = f0 * (f1 / f0) ** np.clip(tau / T, 0, 1)
    w = (tau >= 0) & (fi > 0.85 * f_notch) & (fi < 1.15 * f_notch)
    if not np.any(w):
        return math.nan, math.nan
    beta = np.asarray(sim.beta_pitch[engine])[w]
    d = (np.asarray(sim.x_i[actuator]) - np.asarray(sim.x_a[actuator]))[w]
    return float(0.5 * (beta.max() - beta.min())), float(0.5 * (d.max() - d.min()))


def static_deflection(sim, actuator: str) -> float:
    """Load-path deflection ``x_i - x_a`` at the static equilibrium (the first sample), m."""
    return float(np.asarray(sim.x_i[actuator])[0] - np.asarray(sim.x_a[actuator])[0])


def outside_range(hw, actuator, theta: float, d: float) -> list[str]:
    """Reasons the describing functions are poor at these amplitudes (module docstring)."""
    nl, out = hw.nonlinear, []
    if nl.deadband is not None and d < 3 * nl.deadband.half_width:
        out.append(f"deflection {d:.3g} m within 3 deadband half widths ({nl.deadband.half_width:.3g} m)")
    if nl.friction is not None:
        r = float(np.linalg.norm(gimbal_torque_arm(hw.engine(actuator.engine), actuator)))
        if nl.friction.coulomb_torque > 0.3 * actuator.params.K_ac * r * r * theta:
            out.append("friction torque above 30 % of the actuator torque at the notch (stick-slip)")
    if nl.load_spring is not None and abs(nl.load_spring.cubic) * d * d > 0.3 * actuator.params.K_ac:
        out.append("cubic load spring beyond 30 % of K_ac")
    return out


def run(f, hardware, amplitudes=AMPLITUDES_A, actuator: str | None = None, sweep: dict | None = None,
        band_hz=(3.0, 25.0), progress=None) -> list[dict]:
    """The V12 programme on ``hardware`` (``f``'s mesh, modal data and settings): one row per amplitude."""
    from multibody.exudyn_model import build_exudyn_model

    sweep = dict(SWEEP, **(sweep or {}))
    act = next(a for a in hardware.actuators if a.name == (actuator or hardware.actuators[0].name))
    st = f.settings
    from ..formulations import exudyn_damping

    ex = build_exudyn_model(f.mesh, hardware, n_modes=st.cb_modes, static_modes=st.static_modes,
                            progress=progress, **exudyn_damping(f.damping))
    rows = []
    for amp in amplitudes:
        t0 = time.perf_counter()
        est, sim = swept_sine_test(ex, act.name, amp, sweep["f0_hz"], sweep["f1_hz"], sweep["duration"], sweep["h"],
                                   repeats=sweep["repeats"])
        n = notch(est, band_hz, min_coherence=0.5)
        theta, d = notch_amplitudes(sim, act.name, act.engine, n.freq_hz, sweep)
        bias = {a.name: static_deflection(sim, a.name) for a in hardware.actuators}
        pred = predicted_notch_hz(f.modal, hardware, f.settings, act.name, theta, d, 2 * math.pi * n.freq_hz,
                                  band_hz=band_hz, bias=bias)
        rows.append({"amplitude_A": amp, "exudyn_notch_hz": n.freq_hz, "exudyn_zeta": n.zeta, "masv_df_notch_hz": pred,
                     "theta_rad": theta, "deflection_m": d, "preload_deflection_m": bias[act.name], "outside": outside_range(hardware, act, theta, d),
                     "wall_s": time.perf_counter() - t0, "actuator": act.name})
    return rows


def v12(f, res: CaseResult, amplitudes=AMPLITUDES_A, progress=None, **kw) -> list[dict]:
    """Append the V12 checks (one per amplitude), a table and the notch-against-amplitude figure."""
    rows = run(f, f.hardware, amplitudes, progress=progress, **kw)
    for r in rows:
        note = (f"theta {r['theta_rad']:.3g} rad, deflection {r['deflection_m']:.3g} m at the notch; "
                f"identified zeta {r['exudyn_zeta']:.3g}; {r['wall_s']:.0f} s wall")
        res.checks.append(relative_check("V12", f"apparent notch at {r['amplitude_A']:g} A on {r['actuator']}", "Hz",
                                         r["exudyn_notch_hz"], "Exudyn time simulation (H1, swept sine)",
                                         r["masv_df_notch_hz"], "MASV describing functions", tol.V12_REL, note))
        if r["outside"]:
            res.add_finding(f"V12 at {r['amplitude_A']:g} A: outside the describing-function range: "
                            + "; ".join(r["outside"]), "info", "V12")
    res.tables["V12 notch against amplitude"] = {
        "columns": ["amplitude A", "Exudyn notch Hz", "MASV DF notch Hz", "theta rad", "deflection m", "zeta"],
        "rows": [[r["amplitude_A"], r["exudyn_notch_hz"], r["masv_df_notch_hz"], r["theta_rad"], r["deflection_m"],
                  r["exudyn_zeta"]] for r in rows]}
    res.add_figure("notch_vs_amplitude", notch_figure({f.hardware.name: rows}), "V12")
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
