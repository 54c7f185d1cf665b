"""Run a verification case: build every formulation from the same hardware and compare (SPEC 8).

``fem`` cases: :func:`verification.formulations.build` (FEM -> modal data -> MASV; the same mesh ->
Exudyn -> full linearisation; Pinocchio kinematics), then the checks V3-V11 of
:mod:`verification.suite`.  ``simplex`` cases: the simplex model against its MASV form and the
closed forms: V1, V2, V11.

Library code: no printing; progress goes to the ``progress`` callback as "step k of N" with the
time spent and an estimate of the time left.
"""
from __future__ import annotations

import dataclasses
import hashlib
import time
import traceback
from contextlib import contextmanager
from pathlib import Path

from masv.analysis import load_resonance_modes, pendulum_modes, piston_antiresonances_hz
from masv.validation import ValidationError

from .baseline import v11
from .cases import Case
from .checks import CaseResult
from .paper_figures import paper_figures
from .preflight import suspicious
from .suite import (closed_loop, condensation, cutoff, fem, geometry, modal_route, nonlinear, simplex, stability,
                    structure, time_response)

#: The steps of a FEM case and their typical share of the run (seconds measured on the default
#: core-stage case, 2-core machine): only used to estimate the time left.
FEM_STEPS = {"FEM mesh": 7.4, "FEM modes + exact residual": 3.8, "MASV": 0.1, "Exudyn model": 8.1,
             "Exudyn linearisation": 4.7, "V3 FEM vs analytic": 1.4, "V4 residual vs all modes": 18.7,
             "V5 geometry": 3.0, "V6 spring eigenfrequencies": 0.7, "V7 load stiffness": 0.1,
             "V8 closed loop": 13.3,
             "V8 preload and condensation": 5.0, "V9 step response": 19.9, "V10 cutoff convergence": 0.1,
             "V11 baseline": 0.5, "plots": 0.1}
SIMPLEX_STEPS = {"models": 0.1, "V1 simplex vs MASV": 0.5, "V2 closed forms": 0.5, "V11 baseline": 0.1,
                 "plots": 1.0}
#: Antiresonance search of the baseline quantities: band (Hz) and grid points.
ANTIRESONANCE_BAND_HZ = (2.0, 30.0)
ANTIRESONANCE_POINTS = 800


class _Steps:
    """Times the steps of a case into ``result.timings`` and reports "step k of N"."""

    def __init__(self, result: CaseResult, say, weights: dict):
        self.result, self.say, self.weights = result, say, weights
        self.done_weight, self.k, self.t0 = 0.0, 0, time.perf_counter()

    def _eta(self) -> str:
        elapsed = time.perf_counter() - self.t0
        total = sum(self.weights.values())
        if self.done_weight <= 0 or elapsed < 1.0:
            return f"{elapsed:.0f} s elapsed"
        left = elapsed * (total - self.done_weight) / self.done_weight
        return f"{elapsed:.0f} s elapsed, about {left:.0f} s left"

    @contextmanager
    def __call__(self, name: str):
        self.k += 1
        n = len(self.weights)
        self.say(f"[{self.result.name}] step {self.k}/{n}: {name} ... ({self._eta()})")
        t0 = time.perf_counter()
        yield
        dt = time.perf_counter() - t0
        self.result.timings[name] = round(dt, 3)
        self.done_weight += self.weights.get(name, 0.0)
        self.say(f"[{self.result.name}] step {self.k}/{n}: {name}: {dt:.1f} s")


def config_sha256(case: Case) -> str:
    """SHA-256 of the case file as read (the embedded hardware it names is hashed with the mesh)."""
    if case.source and Path(case.source).is_file():
        return hashlib.sha256(Path(case.source).read_bytes()).hexdigest()
    return ""


def run_case(case: Case, *, quick: bool = False, progress=None, baselines=()) -> CaseResult:
    """Run every check that applies to ``case``.

    A failure of the models inside is reported as the case's error, never raised; a
    ``ValidationError`` (bad input found late) is raised, so the command line can refuse the run
    with exit 2 before writing a report.  ``baselines``: directories searched for V11 baselines
    before the package's own."""
    say = progress or (lambda s: None)
    res = CaseResult(case.name, case.description)
    settings = case.settings(quick)
    res.settings = {"quick": quick, "kind": case.kind, **{k: (list(v) if isinstance(v, tuple) else v)
                                                           for k, v in settings.__dict__.items()}}
    res.provenance["config_sha256"] = config_sha256(case)
    if case.kind == "simplex":
        res.findings += suspicious(case, quick)
    t0 = time.perf_counter()
    try:
        if case.kind == "simplex":
            _run_simplex(case, res, _Steps(res, say, SIMPLEX_STEPS), baselines)
        else:
            _run_fem(case, settings, quick, res, _Steps(res, say, FEM_STEPS), say, baselines)
    except ValidationError:
        raise
    except Exception as exc:  # a failing case is a finding, the others still run
        res.error = f"{type(exc).__name__}: {exc}"
        res.tables["traceback"] = {"columns": ["traceback"], "rows": [[traceback.format_exc()]]}
    res.timings["total"] = round(time.perf_counter() - t0, 3)
    return res


def _baseline(case: Case, quick: bool, values: dict, res: CaseResult, baselines=()):
    res.tables["baseline_values"] = {"columns": ["quantity", "values, Hz"],
                                     "rows": [[k, v] for k, v in values.items()]}
    res.settings["baseline_values"] = values
    checks, missing = v11(case, quick, values, baselines)     # found by content, not by name
    res.checks += checks
    if missing:
        res.add_finding(missing, "info", "V11")


def _run_simplex(case: Case, res: CaseResult, step, baselines=()):
    act, load = case.simplex
    with step("models"):
        s = simplex.build_simplex(act, load)
    with step("V1 simplex vs MASV"):
        simplex.v1(s, res)
    with step("V2 closed forms"):
        simplex.v2(s, res)
    with step("V11 baseline"):
        _baseline(case, False, simplex.simplex_frequencies(act, load), res, baselines)
    with step("plots"):
        rows = simplex.loop_break_and_step(s, res)
    stability.margin_findings(rows, res)
    stability.stability_findings(s.masv, res)


def fem_frequencies(model) -> dict:
    """Baseline quantities of a FEM case (MASV): pendulum and load-resonance frequencies (sorted,
    the ``n_gimbal_modes`` lowest) and the piston antiresonance of each actuator."""
    n = model.modal.n_gimbal_modes
    return {"pendulum_hz": [float(x) for x in pendulum_modes(model, n).frequencies_hz],
            "load_resonance_hz": [float(x) for x in load_resonance_modes(model, n).frequencies_hz],
            "antiresonance_hz": piston_antiresonances_hz(model, band_hz=ANTIRESONANCE_BAND_HZ, n=ANTIRESONANCE_POINTS),
            "actuators": list(model.actuator_names)}


class _Mark:
    """Where a step's output would have gone: the lengths of ``res``'s lists and the keys of its
    dicts at one point of a run.  :meth:`splice` moves what was added after ``later`` (a step run
    out of order) to this point, before what was added in between."""

    _LISTS = ("checks", "findings")
    _DICTS = ("figures", "figure_checks", "settings", "tables")

    def __init__(self, res: CaseResult):
        self.n = {k: len(getattr(res, k)) for k in self._LISTS}
        self.keys = {k: list(getattr(res, k)) for k in self._DICTS}

    def splice(self, res: CaseResult, later: "_Mark") -> None:
        for k in self._LISTS:
            v, a, b = getattr(res, k), self.n[k], later.n[k]
            v[a:] = v[b:] + v[a:b]
        for k in self._DICTS:
            d = getattr(res, k)
            seen, seen_later = set(self.keys[k]), set(later.keys[k])
            before, between = self.keys[k], [x for x in later.keys[k] if x not in seen]
            new = [x for x in d if x not in seen_later]
            items = {x: d[x] for x in before + new + between}
            d.clear()
            d.update(items)


def _run_fem(case: Case, st, quick: bool, res: CaseResult, step, say, baselines=()):
    from . import workers
    from .formulations import build, build_exudyn, linearise, STAGES

    # steps that need only their inputs run on the machine's other core (verification.workers):
    # V3's beam and V4 from the start, V9's simulation once the mesh and the damping are known
    # (one worker process, the steps in this order)
    worker = workers.run_worker()
    fe_pending = None if case.hardware.structure.imported else workers.start(fem.fe_checks, case.hardware,
                                                                            worker=worker)
    pending = None
    try:
        f = build(case, st, exudyn=False, progress=say, step=step)
        pending = time_response.start_step_simulation(f, worker)
        with step(STAGES[3]):
            ex = build_exudyn(f.mesh, f.hardware, st, say, f.damping)
        with step(STAGES[4]):
            f = dataclasses.replace(f, exudyn=ex, linear=linearise(ex))
        _fem_checks(case, f, quick, res, step, say, baselines, pending, fe_pending)
    finally:
        for p in (fe_pending, pending):
            if p is not None:
                p.close()
        if worker is not None:
            worker.close()


def _fem_checks(case: Case, f, quick: bool, res: CaseResult, step, say, baselines, pending, fe_pending):
    from .formulations import mesh_sha256, unloaded

    res.findings += suspicious(case, quick, f.mesh)        # physically suspicious but valid input
    res.provenance["mesh_sha256"] = mesh_sha256(f.mesh)
    res.settings["fe_dofs"] = int(f.mesh.n_dofs)
    res.settings["system_dofs"] = int(f.system.M.shape[0])
    res.settings["fem_modes_hz"] = [float(x) for x in f.modal.frequencies_hz]
    res.settings["masv_dynamic_modes"] = int(f.masv.n_dynamic)
    res.settings["masv_condensation"] = f.masv.condensation
    res.settings["masv_static_modes"] = (
        f"Kelvin-Voigt, damped by C = beta K (beta = {f.masv.structural_beta:.6g} s; beyond the paper)"
        if f.masv.kelvin_voigt else "quasi-static (paper Eqs. 52-61)")
    res.settings["exudyn_cb_modes"] = f.n_cb_modes
    res.settings["exudyn_reduced_coordinates"] = f.n_reduced_coordinates
    res.settings["exudyn_structure_body"] = f.exudyn.metadata.get("structure_body") if f.exudyn is not None else None

    def fe_steps():
        fe_done = None
        with step("V3 FEM vs analytic"):
            fe_done = fe_pending.result() if fe_pending is not None else None
            fem.v3(f.mesh, res, beam=fe_done)
            if f.system.boundary == "free":
                fem.v3_rigid_body(f, res)
        with step("V4 residual vs all modes"):
            if fe_done is not None:
                fem.v4_from(fe_done, res)
            else:
                fem.v4(f.hardware, res, f.system)

    # the steps in the worker process (V3's beam and V4, then V9's simulation) are taken after the
    # plots, so V5-V13 run meanwhile; their checks, findings and figures are then put where a serial
    # run has them (the report is the same either way)
    if fe_pending is None:
        fe_steps()
    fe_at = _Mark(res)
    with step("V5 geometry"):
        geometry.v5(f, res)
    with step("V6 spring eigenfrequencies"):
        f_fem = structure.v6(f, res)
        f_load = structure.v6_load_resonance(f, res)
    with step("V7 load stiffness"):
        structure.v7(f, res)
    with step("V8 closed loop"):
        closed_loop.v8(f, res, progress=say, unloaded=lambda: unloaded(f))
    with step("V8 preload and condensation"):
        condensation.preload_effect(f, res)
        condensation.condensation_cost(f, res, f_fem[: f.modal.n_gimbal_modes])
    if pending is None:
        with step("V9 step response"):
            time_response.v9(f, res, progress=say, pending=pending)
    v9_at = _Mark(res)
    with step("V10 cutoff convergence"):
        cutoff.v10(f, f_fem[: f.modal.n_gimbal_modes], res)
        cutoff.v10_mode_count(f, f_fem[: f.modal.n_gimbal_modes], f_load, res)
    if f.hardware.structure.imported:                      # modes given beside the matrices
        with step("V13 modal route"):
            modal_route.v13(f, res)
    if not f.hardware.nonlinear.off:                       # only cases with nonlinear options
        with step("V12 notch against amplitude"):
            nonlinear.v12(f, res, progress=say)
    with step("V11 baseline"):
        freqs = fem_frequencies(f.masv)
        _baseline(case, quick, freqs, res, baselines)
    with step("plots"):
        cutoff.ks_figure(f, res)
        for name, (fig, check_id) in paper_figures(f, with_fig6=False).items():   # Figs. 5, 7 (6: ks_figure)
            res.add_figure(name, fig, check_id)
    if pending is not None:              # (V9 first: its mark is after V3/V4's, which stays valid)
        after = _Mark(res)
        with step("V9 step response"):
            time_response.v9(f, res, progress=say, pending=pending)
        v9_at.splice(res, after)
    if fe_pending is not None:
        after = _Mark(res)
        fe_steps()
        fe_at.splice(res, after)
    stability.stability_findings(f.masv, res, f.linear.ss)
    res.tables["frequencies"] = {
        "columns": ["quantity"] + [f"mode {k + 1}" for k in range(f.modal.n_gimbal_modes)],
        "rows": [["pendulum (MASV), Hz"] + freqs["pendulum_hz"], ["load resonance (MASV), Hz"] + freqs["load_resonance_hz"],
                 ["piston antiresonance per actuator, Hz"] + freqs["antiresonance_hz"]]}

