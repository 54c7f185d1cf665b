"""V9: a small command step, the Exudyn nonlinear simulation against the MASV linear response.

One actuator is stepped by ``step_amplitude`` (0.1 mA: about 1 mm of stroke with the reference
actuator) for ``step_duration``; the RMS of the difference over the peak is bounded for its
stroke, its engine's pitch angle and its force.  The Exudyn response is taken relative to its
static (loaded) equilibrium.

The simulation is the longest single step of a core-stage run and needs only the mesh, the
hardware, the settings and the damping: :func:`start_step_simulation` runs it in a worker process
(:mod:`verification.workers`: a fresh Exudyn model built from the same inputs, while the main
process builds its own for the linearisation and V3-V8; the time histories are bit-identical to a
simulation of the main process's model) and :func:`v9` takes its result.
"""
from __future__ import annotations

import numpy as np

from masv import signals as sig

from .. import tolerances as tol
from ..checks import CaseResult, bound_check
from ..compare import rms_of_peak


def _linear_step(model, outs, name, t, amp) -> np.ndarray:
    import control

    sub = model.ss[[model.ss.output_labels.index(o) for o in outs], model.ss.input_labels.index(sig.command(name))]
    return np.atleast_2d(control.forced_response(sub, T=t - t[0], U=amp * np.ones_like(t)).outputs)


def _step_actuator(hw, st) -> str:
    return st.step_actuator or hw.actuators[0].name


def step_simulation(exudyn_model, hw, st, progress=None):
    """V9's Exudyn run: a step of ``st.step_amplitude`` on the step actuator for ``st.step_duration``
    at ``st.step_h`` (``multibody.simulate.simulate``, from the static equilibrium), on the linear
    structure body where it applies (``multibody.exudyn_model.linear_twin``: clamped RBE2)."""
    from multibody.exudyn_model import linear_twin
    from multibody.simulate import simulate

    return simulate(linear_twin(exudyn_model), {_step_actuator(hw, st): (lambda t, a=st.step_amplitude: a)}, st.step_duration,
                    st.step_h, progress=progress)


def _worker_step_simulation(mesh, hw, st, damping):
    from ..formulations import build_exudyn

    return step_simulation(build_exudyn(mesh, hw, st, damping=damping, structure_body="auto"), hw, st)


def start_step_simulation(f, worker=None):
    """Start V9's simulation of the formulations ``f`` in a worker process
    (:mod:`verification.workers`: the run's ``worker``, or one of its own; the Exudyn model is built
    there from ``f``'s mesh, hardware, settings and damping); None when steps run in the main
    process, and None on the linear structure body (clamped RBE2): there the simulation costs less
    than the worker's own build of the Exudyn model (core-stage-ambient ``--quick``, idle: 0.42 s of
    simulation in the main process, on the model it has built anyway, against about 1.5 s to build
    it again in the worker), so :func:`v9` simulates the main process's model."""
    from multibody.exudyn_model import linear_body_applies

    from .. import workers

    if linear_body_applies(f.hardware, f.settings.static_modes):
        return None
    return workers.start(_worker_step_simulation, f.mesh, f.hardware, f.settings, f.damping, worker=worker)


def v9(f, res: CaseResult, progress=None, pending=None) -> None:
    """V9 on the formulations ``f``; ``pending``: the simulation started by
    :func:`start_step_simulation` (None: simulated here, on ``f.exudyn``)."""
    from masv import plots

    from ..formulations import all_modes_dynamic

    model, hw, st = f.masv, f.hardware, f.settings
    name = _step_actuator(hw, st)
    eng = next(a.engine for a in hw.actuators if a.name == name)
    amp = st.step_amplitude
    if pending is not None:
        (progress or (lambda s: None))("V9: waiting for the step simulation (worker process)")
        sim = pending.result()
    else:
        sim = step_simulation(f.exudyn, hw, st, progress=progress)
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
        if k in (0, 2):
            what = ("the piston stroke x_a", "the actuator force f")[k // 2]
            res.add_figure(("step", "step_force")[k // 2], plots.step(
                {"MASV linear": (t, y_m[k]), "Exudyn nonlinear": (t, ye)},
                f"step {amp:g} A on {name}" + ("" if k == 0 else ": actuator force"), ("x_a, m", "f, N")[k // 2],
                caption=f"V9: {what} after a {amp:g} A command step on {name}, MASV linear (solid) and the Exudyn "
                        f"nonlinear simulation (dashed, as deviation from its static equilibrium); V9 bounds the RMS "
                        f"difference by {tol.V9_RMS_OF_PEAK:g} of the peak"), "V9")
    res.checks += checks
    res.settings["exudyn_realtime_factor"] = float(sim.realtime_factor)
    res.settings["exudyn_simulation_body"] = sim.metadata.get("structure_body", "ffrf")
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
