"""Nonlinear time simulation of the Exudyn TVC model.

Integrator: Exudyn's generalized-alpha (``spectral_radius`` rho_inf, default 0.9; 1.0 is the
trapezoidal rule without numerical damping), ODE1 actuator states integrated together with the
ODE2 structure/engine coordinates; modified Newton with ``relativeTolerance = 1e-6``
(Exudyn's default 1e-8 stalls for small excitations).

Newton Jacobian (the cost): by default Exudyn differentiates item by item, so the Jacobian lacks
the actuator cross terms (spring force <- ``x_i``, ODE1 right-hand side <- ``x_a``).  For h ~ 1e-3
that inexact Jacobian no longer contracts (modified Newton contractivity 0.5), so Exudyn rebuilds
it every step: on core-stage-ambient (92 CB modes) one ODE2 Jacobian of the flexible body costs
~0.1 s against ~2 ms per residual, and 90 % of the wall time went into rebuilding a Jacobian that
stays wrong (h = 1e-3 was slower than 1e-4).  ``doSystemWideDifferentiation = True`` differentiates
the whole residual, cross terms included: the Jacobian is exact for this nearly linear system
and modified Newton keeps ONE Jacobian for the whole run (~2 residuals per step).
(``jacobian_evaluations`` / ``newton_iterations`` in the result metadata.)

Step size: the generalized-alpha method needs ~20 steps per period of the highest mode whose
response matters (phase error ~ (omega h)^2 / 12, 0.8 % at 20 steps/period).  The servovalve (80 Hz)
and the load/pendulum modes (5-15 Hz) are the modes of interest; structural modes above are excited
only weakly and are damped numerically with rho_inf < 1.  :func:`suggest_step` returns
``1 / (20 f_max)``; the benchmark quantifies the error of h = 1e-3 and 1e-4 against a finer step.

The run starts from the static equilibrium of :func:`multibody.linearize.static_equilibrium`
(actuators frozen as springs under gravity and thrust).
"""
from __future__ import annotations

import time as _time
from dataclasses import dataclass, field
from typing import Callable

import numpy as np

import exudyn as exu

from masv.validation import ValidationError

from .exudyn_model import ExudynTVCModel
from .hydraulics import actuator_force
from .linearize import _Quiet, static_equilibrium


@dataclass(frozen=True)
class SimulationResult:
    """Time histories (SI units) keyed by actuator / engine name.

    ``x_a`` stroke (m), ``f`` force (N), ``dP`` differential pressure (Pa), ``x_i`` ideal piston
    position (m); ``beta_pitch`` / ``beta_yaw`` the relative engine rotation about the gimbal axes
    (rad, Tait-Bryan angles of the Cardan joint, exact).  Values are deviations from nothing: they
    are absolute, the static equilibrium is the first sample.
    """

    time: np.ndarray
    x_a: dict
    f: dict
    dP: dict
    x_i: dict
    beta_pitch: dict
    beta_yaw: dict
    wall_time: float
    h: float
    metadata: dict = field(default_factory=dict)

    @property
    def realtime_factor(self) -> float:
        """Simulated seconds per wall-clock second."""
        return float(self.time[-1] - self.time[0]) / self.wall_time if self.wall_time > 0 else np.inf


def suggest_step(f_max_hz: float, steps_per_period: int = 20) -> float:
    """Step size ``1 / (steps_per_period f_max)``, s."""
    if f_max_hz <= 0:
        raise ValidationError("f_max_hz", "expected a positive frequency")
    return 1.0 / (steps_per_period * f_max_hz)


def _settings_field(ss, path: str):
    """``(object, attribute)`` of the dotted ``path`` in the ``exu.SimulationSettings`` ``ss``."""
    *parents, leaf = path.split(".")
    obj = ss
    for p in parents:
        obj = getattr(obj, p, None)
    if obj is None or not hasattr(obj, leaf):
        raise ValidationError("solver_settings", f"unknown SimulationSettings field {path!r}")
    return obj, leaf


def simulate(model: ExudynTVCModel, commands: dict, t_end: float, h: float,
             progress: Callable[[str], None] | None = None, spectral_radius: float = 0.9,
             relative_tolerance: float = 1e-6, solver_settings: dict | None = None) -> SimulationResult:
    """Simulate from the static equilibrium with command currents ``commands[act](t)`` (A).

    Parameters
    ----------
    model : ExudynTVCModel
    commands : dict actuator -> callable(t) -> float
        Command current, A (``multibody.commands``: ``step``, ``sine``, ``chirp``).  Missing
        actuators get zero command.
    t_end, h : float
        End time and fixed step size, s.
    solver_settings : dict, optional
        Further ``exudyn.SimulationSettings`` values by dotted path, set after this function's own
        (e.g. ``{"linearSolver.solverType": exu.LinearSolverType.EigenSparse}``): the solver
        comparison of ``benchmarks/multibody.py``.  An unknown path is a ``ValidationError``.
    """
    if not (t_end > 0 and h > 0 and h <= t_end):
        raise ValidationError("t_end/h", f"expected 0 < h <= t_end, got h={h}, t_end={t_end}")
    unknown = sorted(set(commands) - set(model.actuators))
    if unknown:
        raise ValidationError("commands", f"unknown actuators {unknown}; actuators: {list(model.actuators)}")
    for path in solver_settings or {}:
        _settings_field(exu.SimulationSettings(), path)          # an unknown field: refused before any work
    say = progress or (lambda s: None)
    mbs = model.mbs
    static_equilibrium(model)
    saved = dict(model.commands)
    for a in model.actuators:
        model.commands[a] = commands.get(a, saved[a])
    n = int(round(t_end / h))
    ss = exu.SimulationSettings()
    ti = ss.timeIntegration
    ti.numberOfSteps = n
    ti.endTime = n * h
    ti.verboseMode = 0
    ti.generalizedAlpha.spectralRadius = spectral_radius
    ti.generalizedAlpha.computeInitialAccelerations = True
    ti.newton.relativeTolerance = relative_tolerance
    ti.newton.absoluteTolerance = 1e-10
    ti.newton.useModifiedNewton = True
    ti.newton.modifiedNewtonJacUpdatePerStep = False     # keep the Jacobian across steps
    # exact Jacobian incl. the spring <-> ODE1 cross terms (module docstring): one Jacobian per run
    ti.newton.numericalDifferentiation.doSystemWideDifferentiation = True
    ss.linearSolver.solverType = exu.LinearSolverType.EXUdense   # ~200 unknowns: dense LU is fastest
    ss.solution.file.write = False           # no solution/coordinatesSolution.txt in the CWD
    ss.solution.sensors.writePeriod = h
    ss.show.computationTime = False
    ss.show.statistics = False
    for path, value in (solver_settings or {}).items():
        obj, leaf = _settings_field(ss, path)
        setattr(obj, leaf, value)
    marks = {"next": 0.1}

    def pre_step(mbs_, t):
        if t >= marks["next"] * ti.endTime - 0.5 * h:
            wall_ = _time.perf_counter() - t0
            say(f"t = {t:.4g} s of {ti.endTime:.4g} s ({wall_:.1f} s wall, "
                f"{t / wall_ if wall_ > 0 else 0.0:.3g} sim-s per wall-s)")
            marks["next"] += 0.1
        return True

    previous_pre_step = mbs.GetPreStepUserFunction()
    if progress is not None:
        say(f"simulate: {n} steps of h = {h:.3g} s to t = {ti.endTime:.4g} s")
        mbs.SetPreStepUserFunction(pre_step)
    t0, c0 = _time.perf_counter(), _time.process_time()
    try:
        with _Quiet():
            mbs.SolveDynamic(ss, solverType=exu.DynamicSolverType.GeneralizedAlpha)
    finally:
        wall = _time.perf_counter() - t0
        cpu = _time.process_time() - c0
        model.commands.update(saved)
        if progress is not None:
            mbs.SetPreStepUserFunction(previous_pre_step)
    stats = {}
    solver = mbs.sys.get("dynamicSolver") if hasattr(mbs, "sys") else None
    if solver is not None:
        stats = {"newton_iterations": int(solver.it.newtonStepsCount),
                 "jacobian_evaluations": int(solver.it.newtonJacobiCount)}
    say(f"simulate: done in {wall:.2f} s wall ({ti.endTime / wall if wall > 0 else 0.0:.3g} sim-s per wall-s"
        + (f", {stats['jacobian_evaluations']} Jacobians, {stats['newton_iterations']} Newton iterations)"
           if stats else ")"))
    data = {}
    for name, it in model.actuators.items():
        d = np.asarray(mbs.GetSensorStoredData(it.sensor_distance))
        y = np.asarray(mbs.GetSensorStoredData(it.sensor_states))
        data[name] = (d[:, 0], d[:, 1] - it.reference_length, y[:, 1])
    time = next(iter(data.values()))[0]
    xa = {k: v[1] for k, v in data.items()}
    xi = {k: v[2] for k, v in data.items()}
    f = {k: actuator_force(model.actuators[k].params, xi[k], xa[k]) for k in data}
    dP = {k: f[k] / model.actuators[k].params.A_p for k in data}
    bp, by = {}, {}
    for name, it in model.engines.items():
        r = np.asarray(mbs.GetSensorStoredData(it.sensor_rotation))
        bp[name], by[name] = r[:, 1], r[:, 2]
    return SimulationResult(time, xa, f, dP, xi, bp, by, wall, h,
                            {"solver": "generalized-alpha", "spectral_radius": spectral_radius,
                             "relative_tolerance": relative_tolerance, "steps": n,
                             "static_modes": model.metadata.get("static_modes"),
                             "structure_body": model.metadata.get("structure_body", "ffrf"),
                             "jacobian": "system-wide numerical differentiation, modified Newton",
                             "solver_settings": {k: str(v) for k, v in (solver_settings or {}).items()},
                             "cpu_s": cpu, **stats})
