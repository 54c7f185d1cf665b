"""V9: a small command step, the Exudyn nonlinear simulation against the MASV linear response.

One actuator is stepped by ``step_amplitude`` (0.1 mA: about 1 mm of stroke with the reference
actuator) for ``step_duration``; the RMS of the difference over the peak is bounded for its
stroke, its engine's pitch angle and its force.  The Exudyn response is taken relative to its
static (loaded) equilibrium.
"""
from __future__ import annotations

import control
import numpy as np

from masv import plots
from masv import signals as sig

from .. import tolerances as tol
from ..checks import CaseResult, bound_check
from ..compare import rms_of_peak


def _linear_step(model, outs, name, t, amp) -> np.ndarray:
    sub = model.ss[[model.ss.output_labels.index(o) for o in outs], model.ss.input_labels.index(sig.command(name))]
    return np.atleast_2d(control.forced_response(sub, T=t - t[0], U=amp * np.ones_like(t)).outputs)


def v9(f, res: CaseResult, progress=None) -> None:
    from multibody.simulate import simulate

    from ..formulations import all_modes_dynamic

    model, hw, st = f.masv, f.hardware, f.settings
    name = st.step_actuator or hw.actuators[0].name
    eng = next(a.engine for a in hw.actuators if a.name == name)
    amp = st.step_amplitude
    sim = simulate(f.exudyn, {name: (lambda t, a=amp: a)}, st.step_duration, st.step_h, progress=progress)
    t = np.asarray(sim.time)
    outs = [sig.actuator_signal("x_a", name), sig.beta(eng, "pitch"), sig.actuator_signal("f", name)]
    y_m = _linear_step(model, outs, name, t, amp)
    y_e = [np.asarray(sim.x_a[name]), np.asarray(sim.beta_pitch[eng]), np.asarray(sim.f[name])]
    checks = []
    for k, (label, unit) in enumerate((("x_a", "m"), ("beta_pitch", "rad"), ("f", "N"))):
        ye = y_e[k] - y_e[k][0]            # deviation from the static equilibrium
        e = rms_of_peak(y_m[k], ye)
        checks.append(bound_check("V9", f"step {amp:g} A on {name}: {label} RMS error / peak", "1", e, "ratio",
                                  tol.V9_RMS_OF_PEAK, "MASV linear", f"Exudyn nonlinear (h {st.step_h:g} s)",
                                  value=float(np.max(np.abs(ye))), reference=float(np.max(np.abs(y_m[k]))),
                                  note=f"peak {np.max(np.abs(y_m[k])):.4g} {unit}; {t.size} samples over "
                                       f"{st.step_duration:g} s", signals=(outs[k], sig.command(name))))
        if k == 0:
            res.add_figure("step", plots.step({"MASV linear": (t, y_m[k]), "Exudyn nonlinear": (t, ye)},
                                              f"step {amp:g} A on {name}", "x_a, m"), "V9")
        if k == 2:
            res.add_figure("step_force", plots.step({"MASV linear": (t, y_m[k]), "Exudyn nonlinear": (t, ye)},
                                                    f"step {amp:g} A on {name}: actuator force", "f, N"), "V9")
    res.checks += checks
    res.settings["exudyn_realtime_factor"] = float(sim.realtime_factor)
    failing = [k for k, c in enumerate(checks) if not c.passed]
    if failing:
        # the static partition's share: the same comparison with every computed mode dynamic
        y_f = _linear_step(all_modes_dynamic(f), outs, name, t, amp)
        for k in failing:
            e = rms_of_peak(y_f[k], y_e[k] - y_e[k][0])
            res.add_finding(
                f"V9 {outs[k]}: {checks[k].error:.4f} of peak with f_c = {model.cutoff_hz:g} Hz; with every "
                f"computed mode dynamic in MASV {e:.4f}: the step excites undamped modes above f_c that MASV "
                f"treats as static (zeta = 0)" + ("" if e <= tol.V9_RMS_OF_PEAK else "; the partition is not the whole cause"),
                "info", "V9")
