"""Run a verification case: build every formulation from the same hardware and compare (SPEC 8).

``fem`` cases: FEM (``fem_models``) -> modal data -> MASV (cutoff + exact residual); the same mesh ->
Exudyn (Craig-Bampton, rigid nozzles, hydraulic actuators) -> full linearisation and nonlinear
simulation; Pinocchio for the gimbal kinematics.  Checks V3-V11.
``simplex`` cases: the simplex model against its MASV form and the closed forms: V1, V2, V11.

Library code: no printing; progress goes to the ``progress`` callback.
"""
from __future__ import annotations

import dataclasses
import math
import time
from contextlib import contextmanager

import control
import numpy as np

from masv import signals as sig
from masv.analysis import (loop_break_margins, loop_break_response, load_resonance_modes, pendulum_modes,
                           piston_antiresonance_hz, unstable_eigenvalues)
from masv.frequency import dense_frequency_response, frequency_response
from masv.model import build_masv
from masv.partition import load_stiffness, load_stiffness_convergence, partition_modes
from masv.simplex import (load_resonance_frequency_hz, pendulum_frequency_hz, simplex_modal_data,
                          simplex_model)
from masv import plots
from masv.validation import ValidationError

from . import tolerances as tol
from .baseline import v11
from .cases import Case
from .checks import CaseResult, absolute_check, bound_check, flag_check, relative_check
from .compare import (damping_ratio, match_eigenvalues, response_differences, rms_of_peak, tet10_volume,
                      upper_eigenvalues)

#: Load modes with less damping than this are reported as findings.
MIN_LOAD_MODE_DAMPING = 0.05


class _Timer:
    def __init__(self, result: CaseResult, say):
        self.result, self.say = result, say

    @contextmanager
    def __call__(self, step: str):
        self.say(f"[{self.result.name}] {step} ...")
        t0 = time.perf_counter()
        yield
        dt = time.perf_counter() - t0
        self.result.timings[step] = round(dt, 3)
        self.say(f"[{self.result.name}] {step}: {dt:.1f} s")


def run_case(case: Case, *, quick: bool = False, progress=None, baselines=()) -> CaseResult:
    """Run every check that applies to ``case``; a failure inside is reported, never raised,
    except bad input found late (a ``ValidationError``), which ends the run (exit 2, no report).
    ``baselines``: directories searched for V11 baselines before the package's own."""
    say = progress or (lambda s: None)
    res = CaseResult(case.name, case.description)
    settings = case.settings(quick)
    res.settings = {"quick": quick, "kind": case.kind, **{k: (list(v) if isinstance(v, tuple) else v)
                                                           for k, v in settings.__dict__.items()}}
    t0 = time.perf_counter()
    try:
        if case.kind == "simplex":
            _run_simplex(case, res, _Timer(res, say), baselines)
        else:
            _run_fem(case, settings, quick, res, _Timer(res, say), say, baselines)
    except ValidationError:
        raise
    except Exception as exc:  # a failing case is a finding, the others still run
        import traceback
        res.error = f"{type(exc).__name__}: {exc}"
        res.tables["traceback"] = {"columns": ["traceback"], "rows": [[traceback.format_exc()]]}
    res.timings["total"] = round(time.perf_counter() - t0, 3)
    return res


# -- simplex ------------------------------------------------------------------------------------

def simplex_frequencies(actuator, load) -> dict:
    """The baseline quantities of a simplex case."""
    return {"pendulum_hz": [pendulum_frequency_hz(actuator, load)],
            "load_resonance_hz": [load_resonance_frequency_hz(load)]}


def _run_simplex(case: Case, res: CaseResult, step, baselines=()):
    act, load = case.simplex
    with step("models"):
        sx = simplex_model(act, load)
        model = build_masv(simplex_modal_data(load), act)
    f = np.geomspace(0.1, 100.0, 400)
    with step("V1 simplex vs MASV"):
        e1 = np.sort_complex(np.linalg.eigvals(sx.A))
        e2 = np.sort_complex(np.linalg.eigvals(model.ss.A))
        a, b = match_eigenvalues(e1, e2)
        err = float(np.max(np.abs(a - b)) / np.max(np.abs(a)))
        res.checks.append(bound_check("V1", "closed-loop eigenvalues (all 6), max |d lambda| / max |lambda|", "1", err,
                                      "relative", tol.V1_REL, "simplex Eqs. 15-23", "MASV (rigid mode + R_res = 1/K_L)"))
        Hs = dense_frequency_response(sx.A, sx.B, sx.C, sx.D, f)
        Hm = frequency_response(model, f, [sig.command("A1")], [sig.beta("E1", "pitch"), sig.actuator_signal("x_a", "A1")])
        for k, name in enumerate(("beta/i_c", "x_a/i_c")):
            e = float(np.max(np.abs(Hm[:, k, 0] - Hs[:, k, 0]) / np.abs(Hs[:, k, 0])))
            res.checks.append(bound_check("V1", f"frequency response {name}, 0.1-100 Hz, max relative difference", "1", e,
                                          "relative", tol.V1_REL, "simplex Eqs. 15-23", "MASV structured response"))
    with step("V2 closed forms"):
        fp_cf, fl_cf = pendulum_frequency_hz(act, load), load_resonance_frequency_hz(load)
        # pendulum mode of the simplex matrices with x_i frozen: the (beta, beta') block of Eq. 21
        fp_ss = math.sqrt(-sx.A[5, 4]) / (2 * math.pi)
        res.checks.append(relative_check("V2", "pendulum frequency f_p", "Hz", fp_cf, "closed form Eq. 9", fp_ss,
                                         "simplex Eq. 21 (x_i frozen)", tol.V2_CLOSED_FORM_REL))
        res.checks.append(relative_check("V2", "pendulum frequency f_p", "Hz", fp_cf, "closed form Eq. 9",
                                         pendulum_modes(model, 1).frequencies_hz[0], "MASV pendulum mode", tol.V2_CLOSED_FORM_REL))
        z = control.zeros(sx[1, 0])
        z = z[np.abs(z.imag) > 0]
        fz = float(np.abs(z[np.argmin(np.abs(np.abs(z) - 2 * math.pi * fl_cf))]) / (2 * math.pi)) if z.size else math.nan
        res.checks.append(relative_check("V2", "x_a/i_c transmission zero", "Hz", fl_cf, "closed form Eq. 10", fz,
                                         "simplex x_a/i_c zeros", tol.V2_CLOSED_FORM_REL))
        res.checks.append(relative_check("V2", "load resonance f_L", "Hz", fl_cf, "closed form Eq. 10",
                                         load_resonance_modes(model, 1).frequencies_hz[0], "MASV load-resonance mode",
                                         tol.V2_CLOSED_FORM_REL))
        f_ar = piston_antiresonance_hz(model, 0, band_hz=(0.2 * fl_cf, 4 * fl_cf))
        res.checks.append(relative_check("V2", "piston antiresonance |x_a/i_c| notch", "Hz", fl_cf, "closed form Eq. 10",
                                         f_ar, "MASV frequency response", tol.V2_ANTIRESONANCE_REL))
    _baseline(case, False, simplex_frequencies(act, load), res, baselines)
    with step("plots"):
        res.figures["bode_x_a"] = plots.bode(f, {"simplex": Hs[:, 1, 0], "MASV": Hm[:, 1, 0]}, "x_a / i_c", "m/A")
        res.figures["bode_beta"] = plots.bode(f, {"simplex": Hs[:, 0, 0], "MASV": Hm[:, 0, 0]}, "beta / i_c", "rad/A")
        fl = np.geomspace(0.05, 300, 1500)
        mg = loop_break_margins(model, 0)
        res.figures["nichols"] = plots.nichols({"MASV loop break A1": loop_break_response(model, 0, fl)},
                                               "servo loop break", {"MASV loop break A1": mg})
        t = np.linspace(0, 1.0, 1001)
        r = control.forced_response(sx, T=t, U=1e-4 * np.ones_like(t))
        res.figures["step"] = plots.step({"simplex x_a": (t, r.outputs[1])}, "step 1e-4 A", "x_a, m")
    res.tables["margins"] = {"columns": ["actuator", "gain margin dB", "at Hz", "phase margin deg", "at Hz"],
                             "rows": [["A1", mg.gain_margin_db, mg.phase_crossover_hz, mg.phase_margin_deg,
                                       mg.gain_crossover_hz]]}
    _stability_findings(model, res)


def _baseline(case: Case, quick: bool, values: dict, res: CaseResult, baselines=()):
    res.tables["baseline_values"] = {"columns": ["quantity", "values, Hz"],
                                     "rows": [[k, v] for k, v in values.items()]}
    res.settings["baseline_values"] = values
    checks, missing = v11(case, quick, values, baselines)     # found by content, not by name
    res.checks += checks
    if missing:
        res.add_finding(missing, "info", "V11")


PAPER_MODAL_DAMPING = 0.005     # the paper's default modal damping ratio (SPEC 4.1)


def _stability_findings(model, res: CaseResult, ss_ex=None):
    """Unstable or barely damped closed-loop modes are findings (never silently passed).

    The cross-verification runs with undamped elastic modes (``analysis.zeta = 0``, README); when
    that makes MASV unstable, the same model is rebuilt with the paper's 0.5 % modal damping and
    the finding says whether the instability survives it, and whether the Exudyn linearisation
    shows it too."""
    un = sorted(unstable_eigenvalues(model), key=lambda z: -z.real)
    if un:
        z = un[0]
        msg = (f"UNSTABLE: MASV has {len(un)} eigenvalue(s) with positive real part, e.g. "
               f"{z.real:.4g}{z.imag:+.4g}j rad/s ({abs(z) / 2 / math.pi:.2f} Hz, zeta {damping_ratio(z):.2e})")
        if ss_ex is not None:
            ev = np.linalg.eigvals(ss_ex.A)
            ze = ev[np.argmax(ev.real)]
            msg += (f"; the Exudyn linearisation's least stable eigenvalue is {ze.real:.4g}{ze.imag:+.4g}j rad/s "
                    f"({abs(ze) / 2 / math.pi:.2f} Hz, zeta {damping_ratio(ze):.2e})")
        md = model.modal
        if np.all(md.zeta[md.n_rigid:] == 0) and md.n_modes > md.n_rigid:
            damped = build_masv(md, list(model.actuators), cutoff_hz=model.cutoff_hz,
                                residual=model.partition.residual, zeta=PAPER_MODAL_DAMPING)
            n_d = len(unstable_eigenvalues(damped))
            msg += (f"; with the paper's {100 * PAPER_MODAL_DAMPING:g} % modal damping MASV has {n_d}: "
                    + ("an undamped elastic mode coupled to the servo loop (a finding of the zeta = 0 "
                       "cross-verification, not of the damped design model)" if n_d == 0 else
                       "the instability is not an artefact of zero structural damping"))
        res.findings.append(msg)
    ev = upper_eigenvalues(np.linalg.eigvals(model.ss.A), 30.0)
    osc = [z for z in ev if z.imag > 1e-6 and abs(z) > 2 * math.pi * 2]
    low = [z for z in osc if damping_ratio(z) < MIN_LOAD_MODE_DAMPING]
    if low:
        z = min(low, key=damping_ratio)
        res.findings.append(f"barely damped closed-loop mode(s) below 30 Hz: zeta = {damping_ratio(z):.4f} at "
                            f"{abs(z) / 2 / math.pi:.2f} Hz (threshold {MIN_LOAD_MODE_DAMPING})")


# -- FEM cases ----------------------------------------------------------------------------------

def _run_fem(case: Case, st, quick: bool, res: CaseResult, step, say, baselines=()):
    from fem_models.modes import compute_modal_data, full_fem_frequencies_hz
    from fem_models.structures import build_structure
    from fem_models.system import assemble_system
    from multibody.exudyn_model import build_exudyn_model
    from multibody.kinematics import GimbalKinematics
    from multibody.linearize import spring_eigenfrequencies_hz, static_load_compliance

    hw = case.hardware
    acts = {a.name: a.params for a in hw.actuators}
    names = hw.actuator_names
    m, n_e = len(names), len(hw.engines)
    K_ac = np.array([a.params.K_ac for a in hw.actuators])

    with step("FEM mesh"):
        mesh = build_structure(hw, maxh=st.maxh, progress=say)
        system = assemble_system(mesh, hw)
    res.settings["fe_dofs"] = int(mesh.n_dofs)
    res.settings["system_dofs"] = int(system.M.shape[0])
    with step("FEM modes + exact residual"):
        modal = compute_modal_data(system, hw, n_modes=2 * n_e + st.fem_modes, zeta=st.zeta, residual=True, progress=say)
    res.settings["fem_modes_hz"] = [float(x) for x in modal.frequencies_hz]
    with step("MASV"):
        model = build_masv(modal, acts, cutoff_hz=st.cutoff_hz, residual=st.residual)
    res.settings["masv_dynamic_modes"] = int(model.n_dynamic)
    with step("Exudyn model"):
        ex = build_exudyn_model(mesh, hw, n_modes=st.cb_modes, static_modes=st.static_modes, zeta=st.zeta, progress=say)
    res.settings["exudyn_cb_modes"] = int(ex.metadata.get("n_cb_modes", st.cb_modes)) if hasattr(ex, "metadata") else st.cb_modes
    with step("Exudyn linearisation"):
        parts, ss_ex = _linearised(ex)

    with step("V3 FEM vs analytic"):
        _v3(case, mesh, res)
    with step("V4 residual vs all modes"):
        _v4(hw, res, say)
    with step("V5 geometry"):
        _v5(hw, mesh, modal, ex, GimbalKinematics(hw), res)
    with step("V6 spring eigenfrequencies"):
        fp = pendulum_modes(model).frequencies_hz
        n6 = int(max(modal.n_rigid, np.sum(fp < 0.5 * st.cutoff_hz)))
        n6 = min(n6, 2 * n_e + 8)
        f_fem = full_fem_frequencies_hz(system, n6, actuator_stiffness=K_ac, loads=True)
        f_ex = spring_eigenfrequencies_hz(ex, n6, parts=parts)
        for k in range(n6):
            res.checks.append(relative_check("V6", f"spring mode {k + 1} frequency", "Hz", f_fem[k], "full FEM",
                                             fp[k], f"MASV (f_c {st.cutoff_hz:g} Hz)", tol.V6_REL))
            res.checks.append(relative_check("V6", f"spring mode {k + 1} frequency", "Hz", f_fem[k], "full FEM",
                                             f_ex[k], "Exudyn (actuators frozen)", tol.V6_REL))
    with step("V7 load stiffness"):
        Ks = load_stiffness(modal, 1e-9)          # rigid modes dynamic, every elastic mode static (Eq. 52)
        sc = static_load_compliance(ex, parts)
        for j, a in enumerate(names):
            res.checks.append(relative_check("V7", f"load stiffness K_s[{a}]", "N/m", Ks[j], "MASV Eq. 52 (exact residual)",
                                             sc["K_L"][j], "Exudyn static compliance", tol.V7_REL,
                                             note="inertia-relieved elastic compliance, gimbals free"))
        # the whole matrix: cross-actuator coupling through the backup structure (C_s off-diagonal)
        Cm = partition_modes(modal, 1e-9, residual=True).C_s
        scale = np.sqrt(np.outer(np.diag(Cm), np.diag(Cm)))
        err = np.abs(sc["C"] - Cm) / scale
        jk = np.unravel_index(np.argmax(err), err.shape)
        coup = np.abs(Cm / scale - np.eye(m))
        res.checks.append(bound_check(
            "V7", "static compliance matrix C_s, every entry (cross-actuator coupling included)", "1",
            float(err.max()), "relative", tol.V7_REL, "MASV Eq. 52 (exact residual)", "Exudyn static compliance",
            note=f"|C_ex - C_masv|_jk / sqrt(C_jj C_kk), largest at ({names[jk[0]]}, {names[jk[1]]}); "
                 f"largest coupling |C_jk|/sqrt(C_jj C_kk) = {coup.max():.3g}"))
    with step("V8 closed loop"):
        def unloaded():
            """MASV and the Exudyn linearisation of the same hardware without gravity and thrust."""
            hw0 = dataclasses.replace(hw, gravity=np.zeros(3),
                                      engines=tuple(dataclasses.replace(e, thrust=0.0) for e in hw.engines))
            md0 = dataclasses.replace(modal, gravity=np.zeros(3),
                                      engines=tuple(dataclasses.replace(e, thrust=0.0) for e in modal.engines))
            ex0 = build_exudyn_model(mesh, hw0, n_modes=st.cb_modes, static_modes=st.static_modes, zeta=st.zeta)
            return build_masv(md0, acts, cutoff_hz=st.cutoff_hz, residual=st.residual), _linearised(ex0)[1]

        figs8 = _v8(model, ss_ex, hw, st, res, unloaded)
    with step("V9 step response"):
        _v9(model, ex, hw, st, res)
    with step("V10 cutoff convergence"):
        _v10(modal, acts, st, f_fem[: modal.n_rigid], K_ac, res)
    with step("V11 baseline"):
        freqs = fem_frequencies(model)
        _baseline(case, quick, freqs, res, baselines)
    with step("plots"):
        res.figures.update(figs8)
        conv = load_stiffness_convergence(modal)
        res.figures["ks_convergence"] = plots.ks_convergence(conv, f"{case.name}: K_s against cutoff (paper Fig. 6)")
    _stability_findings(model, res, ss_ex)
    res.tables["frequencies"] = {
        "columns": ["quantity"] + [f"mode {k + 1}" for k in range(modal.n_rigid)],
        "rows": [["pendulum (MASV), Hz"] + freqs["pendulum_hz"], ["load resonance (MASV), Hz"] + freqs["load_resonance_hz"],
                 ["piston antiresonance per actuator, Hz"] + freqs["antiresonance_hz"]]}


def _linearised(ex):
    """The Exudyn model's full linearisation: its parts and the named ``control.StateSpace``."""
    from multibody.linearize import linearized_parts, state_matrices

    parts = linearized_parts(ex)
    A, B, C, D, state_names = state_matrices(parts)
    return parts, control.ss(A, B, C, D, inputs=parts.input_names, outputs=parts.output_names, states=state_names)


def fem_frequencies(model) -> dict:
    """Baseline quantities of a FEM case (MASV): pendulum and load-resonance frequencies (sorted,
    the ``n_rigid`` lowest) and the piston antiresonance of each actuator."""
    n = model.modal.n_rigid
    return {"pendulum_hz": [float(x) for x in pendulum_modes(model, n).frequencies_hz],
            "load_resonance_hz": [float(x) for x in load_resonance_modes(model, n).frequencies_hz],
            "antiresonance_hz": [piston_antiresonance_hz(model, j, band_hz=(2.0, 30.0), n=800)
                                 for j in range(model.modal.n_actuators)],
            "actuators": list(model.actuator_names)}


def _v3(case: Case, mesh, res: CaseResult):
    from fem_models.structures import cantilever_box
    import scipy.sparse.linalg as spla

    rho = mesh.material.rho
    V = tet10_volume(mesh.nodes, mesh.elements["Tet10"])
    res.checks.append(relative_check("V3", "structure mass", "kg", rho * V, "rho x isoparametric Tet10 volume",
                                     mesh.total_mass(), "FE mass matrix e^T M e", tol.V3_MASS_REL))
    # the yardstick: a clamped steel beam 2.0 x 0.1 x 0.14 m against Euler-Bernoulli
    E, nu, rho_b, L, b, h = 2.0e11, 0.3, 7850.0, 2.0, 0.1, 0.14
    errs = []
    for maxh in (0.1, 0.05):
        beam = cantilever_box(L, b, h, E, nu, rho_b, maxh)
        keep = np.ones(beam.n_dofs, bool)
        keep[(3 * beam.node_set("clamp").nodes[:, None] + np.arange(3)).ravel()] = False
        w2 = spla.eigsh(beam.K[keep][:, keep].tocsc(), k=2, M=beam.M[keep][:, keep].tocsc(), sigma=-1.0,
                        which="LM", return_eigenvectors=False)
        f = np.sort(np.sqrt(w2)) / (2 * math.pi)
        fe = [1.875104068711961**2 * math.sqrt(E * I / (rho_b * b * h * L**4)) / (2 * math.pi)
              for I in (h * b**3 / 12, b * h**3 / 12)]
        if maxh == 0.1:
            for k, plane in enumerate(("weak", "strong")):
                res.checks.append(relative_check("V3", f"cantilever first bending ({plane} axis), maxh {maxh} m", "Hz",
                                                 fe[k], "Euler-Bernoulli", f[k], "FEM Tet10", tol.V3_BEAM_REL,
                                                 note="Timoshenko correction < 0.3 % at L/h >= 14"))
        errs.append(abs(f[0] / fe[0] - 1))
    res.checks.append(flag_check("V3", f"cantilever converges under refinement ({errs[0]:.2%} at 0.1 m -> {errs[1]:.2%} at 0.05 m)",
                                 errs[1] < errs[0], "Euler-Bernoulli", "FEM Tet10"))


def _v4(hw, res: CaseResult, say):
    """Exact residual + computed modes against the dense sum over all modes, on a coarse model."""
    import scipy.linalg as sla
    from fem_models.modes import compute_modal_data
    from fem_models.structures import build_structure
    from fem_models.system import assemble_system

    maxh = hw.structure.maxh
    system = None
    for factor in (1.5, 2.0, 3.0, 4.0):
        mesh = build_structure(hw, maxh=maxh * factor)
        system = assemble_system(mesh, hw)
        if system.M.shape[0] <= 3500:
            break
    if system.M.shape[0] > 3500:
        from fem_models.configs import load_config
        small = load_config("single-engine")
        system = assemble_system(build_structure(small, maxh=0.3), small)
        hw = small
    n_e = len(hw.engines)
    md = compute_modal_data(system, hw, n_modes=2 * n_e + 10, residual=True)
    w2, V = sla.eigh(system.K.toarray(), system.M.toarray())
    nr = md.n_rigid
    g = V[:, nr:].T @ system.B
    C_all = g.T @ (g / w2[nr:, None])
    C = md.R_res + md.gamma[nr:].T @ (md.gamma[nr:] / md.omega[nr:, None] ** 2)
    err = float(np.abs(C - C_all).max() / np.abs(C_all).max())
    res.checks.append(bound_check("V4", f"stroke compliance R_res + {md.n_modes - nr} modes vs all {w2.size - nr} modes "
                                  f"({hw.name}, {system.M.shape[0]} DoF)", "1", err, "relative", tol.V4_REL,
                                  "dense sum over all elastic modes", "one-factorisation residual (SPEC 6.4)",
                                  note="max entry error / max entry"))


def _v5(hw, mesh, modal, ex, kin, res: CaseResult):
    from multibody.exudyn_model import marker_points

    mk = marker_points(ex)
    a_pin, b_pin = kin.attach_points(kin.neutral())
    p_pin = kin.lines_of_action(kin.neutral())
    G0 = kin.stroke_jacobian(kin.neutral())          # (m, 2 n_e)
    rows = []
    worst = {"a": 0.0, "b": 0.0, "p": 0.0, "fem": 0.0, "arm": 0.0}
    for j, act in enumerate(hw.actuators):
        eng = hw.engine(act.engine)
        a_fem = mesh.node_set(f"attach:{act.name}").centroid(mesh.nodes)
        ex_a, ex_b, ex_p = (np.asarray(mk["actuators"][act.name][k]) for k in ("a", "b", "p"))
        arms = [float(act.line_of_action @ np.cross(ax, act.engine_point - eng.gimbal)) for ax in (eng.pitch_axis, eng.yaw_axis)]
        e0 = list(hw.engine_names).index(eng.name)
        worst["a"] = max(worst["a"], np.abs(a_pin[j] - act.structure_point).max(), np.abs(ex_a - act.structure_point).max())
        worst["fem"] = max(worst["fem"], np.abs(a_fem - act.structure_point).max())
        worst["b"] = max(worst["b"], np.abs(b_pin[j] - act.engine_point).max(), np.abs(ex_b - act.engine_point).max())
        worst["p"] = max(worst["p"], np.abs(p_pin[j] - act.line_of_action).max(), np.abs(ex_p - act.line_of_action).max())
        worst["arm"] = max(worst["arm"], max(abs(G0[j, 2 * e0 + k] - arms[k]) for k in range(2)))
        rows.append([act.name, act.engine, *np.round(act.structure_point, 6), *np.round(act.engine_point, 6),
                     *np.round(act.line_of_action, 6), round(arms[0], 6), round(arms[1], 6),
                     float(np.abs(a_fem - act.structure_point).max()), float(np.abs(ex_a - act.structure_point).max())])
    res.tables["geometry"] = {"columns": ["actuator", "engine", "a_x", "a_y", "a_z", "b_x", "b_y", "b_z", "p_x", "p_y", "p_z",
                                          "arm pitch m", "arm yaw m", "|a_FEM - a| m", "|a_Exudyn - a| m"], "rows": rows}
    for key, what, srcs in (("a", "structure attach points a", "Pinocchio frames / Exudyn markers"),
                            ("fem", "structure attach points a", "FEM patch weighted centroids"),
                            ("b", "engine attach points b", "Pinocchio frames / Exudyn markers"),
                            ("p", "lines of action p", "Pinocchio / Exudyn markers"),
                            ("arm", "moment arms p.(axis x (b - G))", "Pinocchio stroke Jacobian G(0)")):
        res.checks.append(bound_check("V5", f"{what}: largest deviation", "m" if key != "p" else "1", worst[key], "absolute",
                                      tol.V5_ABS_M if key != "p" else tol.V5_REL, "hardware description" if key != "arm" else "closed form",
                                      srcs))
    # rigid-mode gamma against the Pinocchio stroke Jacobian times the modes' gimbal angles
    nr = modal.n_rigid
    beta = np.zeros((2 * len(hw.engines), nr))
    for i, e in enumerate(modal.engines):
        beta[2 * i:2 * i + 2] = np.linalg.pinv(e.axes) @ e.psi_tilde[:, :nr]
    g_pin = (G0 @ beta).T                              # (nr, m)
    err = float(np.abs(modal.gamma[:nr] - g_pin).max() / np.abs(g_pin).max())
    res.checks.append(bound_check("V5", "rigid-mode gamma vs Pinocchio stroke Jacobian x gimbal angles", "1", err,
                                  "relative", tol.V5_REL, "Pinocchio G(0) beta_k", "FEM modal gamma"))


def _fb_output(ss_ex, name, params):
    """Row combination of the Exudyn system giving the valve feedback torque k_fb x_a + k_d z_d'."""
    out = ss_ex.output_labels
    xa = ss_ex.C[out.index(sig.actuator_signal("x_a", name))]
    f = ss_ex.C[out.index(sig.actuator_signal("f", name))]
    zd = np.zeros(ss_ex.nstates)
    zd[ss_ex.state_labels.index(sig.actuator_signal("z_d", name))] = 1.0
    return params.k_fb * xa + params.k_d * (-zd / params.tau_d + f / params.A_p)


def _v8(model, ss_ex, hw, st, res: CaseResult, unloaded=None) -> dict:
    names = hw.actuator_names
    acts = {a.name: a.params for a in hw.actuators}
    ev_m = upper_eigenvalues(np.linalg.eigvals(model.ss.A), st.eig_max_hz)
    ev_e = upper_eigenvalues(np.linalg.eigvals(ss_ex.A), st.eig_max_hz * 1.2)
    a, b = match_eigenvalues(ev_m, ev_e)
    for k, (za, zb) in enumerate(zip(a, b)):
        res.checks.append(relative_check("V8", f"closed-loop eigenvalue {k + 1} |lambda|/2pi (zeta {damping_ratio(za):.3f} / "
                                         f"{damping_ratio(zb):.3f})", "Hz", abs(za) / 2 / math.pi, "MASV",
                                         abs(zb) / 2 / math.pi, "Exudyn linearised", tol.V8_FREQ_REL))
    if a.size < ev_m.size:
        res.checks.append(flag_check("V8", f"every MASV eigenvalue below {st.eig_max_hz} Hz has an Exudyn partner",
                                     False, "MASV", "Exudyn linearised"))
    f = np.geomspace(st.band_hz[0], st.band_hz[1], st.n_freq)
    direct_pairs = [(sig.command(a.name), sig.actuator_signal("x_a", a.name)) for a in hw.actuators]
    pairs = list(direct_pairs)
    first = hw.actuators[0]
    others = [a for a in hw.actuators[1:]]
    for o in others[:3]:
        pairs.append((sig.command(first.name), sig.actuator_signal("x_a", o.name)))       # cross-coupling
    for e in hw.engines:
        a_e = [a for a in hw.actuators if a.engine == e.name]
        if a_e:
            pairs.append((sig.command(a_e[0].name), sig.beta(e.name, "pitch")))
    ins = sorted({p[0] for p in pairs})
    outs = sorted({p[1] for p in pairs})
    Hm = frequency_response(model, f, ins, outs)
    He = _exudyn_response(ss_ex, f, ins, outs)
    for i_name, o_name in pairs:
        i, o = ins.index(i_name), outs.index(o_name)
        peak = np.abs(Hm[:, o, i]).max()
        direct = np.abs(Hm[:, outs.index(sig.actuator_signal("x_a", first.name)), ins.index(sig.command(first.name))]).max() \
            if sig.command(first.name) in ins and sig.actuator_signal("x_a", first.name) in outs else peak
        if peak < 1e-9 * direct:
            continue          # no coupling path in either model: nothing to compare
        db, deg, npts = response_differences(Hm[:, o, i], He[:, o, i], tol.V8_DYNAMIC_RANGE_DB)
        q = f"{o_name}/{i_name}"
        note = f"{npts} of {f.size} frequencies {st.band_hz[0]:g}-{st.band_hz[1]:g} Hz within {tol.V8_DYNAMIC_RANGE_DB:g} dB of the peak"
        if o_name.startswith("x_a[") and (i_name, o_name) not in direct_pairs:
            note += f"; this coupling peaks {20 * np.log10(peak / direct):.1f} dB relative to the direct stroke response"
        res.checks.append(bound_check("V8", f"{q} magnitude", "dB", db, "dB", tol.V8_MAG_DB, "MASV", "Exudyn linearised", note=note))
        res.checks.append(bound_check("V8", f"{q} phase", "deg", deg, "deg", tol.V8_PHASE_DEG, "MASV", "Exudyn linearised", note=note))
    _v8_diagnosis(model, f, ins, outs, He, res, unloaded)
    figs = {}
    j0 = (ins.index(sig.command(first.name)), outs.index(sig.actuator_signal("x_a", first.name)))
    figs["bode_x_a"] = plots.bode(f, {"MASV": Hm[:, j0[1], j0[0]], "Exudyn": He[:, j0[1], j0[0]]},
                                  f"x_a/i_c [{first.name}]", "m/A")
    eb = sig.beta(first.engine, "pitch")
    if eb in outs:
        figs["bode_beta"] = plots.bode(f, {"MASV": Hm[:, outs.index(eb), j0[0]], "Exudyn": He[:, outs.index(eb), j0[0]]},
                                       f"beta_pitch[{first.engine}]/i_c[{first.name}]", "rad/A")
    if others:
        oc = sig.actuator_signal("x_a", others[0].name)
        figs["bode_cross"] = plots.bode(f, {"MASV": Hm[:, outs.index(oc), j0[0]], "Exudyn": He[:, outs.index(oc), j0[0]]},
                                        f"cross-coupling x_a[{others[0].name}]/i_c[{first.name}]", "m/A")
    # loop breaks: MASV directly; Exudyn from its closed loop, L = T/(1 - T), T = fb/(k_tm i_c)
    fl = np.geomspace(0.1, 200.0, 3000)     # dense: undamped (zeta = 0) resonances are narrow
    rows, loops, margins = [], {}, {}
    for j, name in enumerate(names):
        mg = loop_break_margins(model, j)
        rows.append([name, mg.gain_margin_db, mg.phase_crossover_hz, mg.phase_margin_deg, mg.gain_crossover_hz])
        if j == 0:       # the Nichols overlay: the Exudyn loop of the first actuator (a dense solve per frequency)
            p = acts[name]
            sub = control.ss(ss_ex.A, ss_ex.B[:, [ss_ex.input_labels.index(sig.command(name))]],
                             _fb_output(ss_ex, name, p)[None, :], np.zeros((1, 1)))
            T = np.asarray(control.frequency_response(sub, 2 * np.pi * fl).complex).ravel() / p.k_tm
            loops = {f"MASV {name}": loop_break_response(model, j, fl), f"Exudyn {name}": T / (1 - T)}
            margins = {f"MASV {name}": mg}
    res.tables["margins"] = {"columns": ["actuator", "gain margin dB", "at Hz", "phase margin deg", "at Hz"], "rows": rows}
    figs["nichols"] = plots.nichols(loops, f"servo loop break {names[0]} (other loops closed)", margins)
    return figs


def _all_modes_dynamic(model):
    """The same MASV model with every computed mode dynamic (only the exact residual static): the
    diagnosis of a failing comparison (is the quasi-static treatment above f_c the cause?)."""
    return build_masv(model.modal, list(model.actuators), cutoff_hz=None, residual=model.partition.residual)


def _exudyn_response(ss_ex, f, ins, outs):
    """Exudyn linearised frequency response (n_f, n_out, n_in) by python-control (dense)."""
    resp = control.frequency_response(ss_ex[[ss_ex.output_labels.index(o) for o in outs],
                                            [ss_ex.input_labels.index(i) for i in ins]], 2 * np.pi * f)
    return np.asarray(resp.complex).reshape(len(outs), len(ins), f.size).transpose(2, 0, 1)


def _v8_diagnosis(model, f, ins, outs, He, res: CaseResult, unloaded=None):
    """For each failing V8 response check, say whether the static partition is the cause: the same
    comparison with every computed mode dynamic (only the exact residual static).  The static
    condensation neglects gravity and thrust on the static modes (paper Section 4, SPEC 4.2), so a
    difference that vanishes here is the partition's, one that stays is elsewhere (e.g. the
    linearisation point: Exudyn linearises about the loaded equilibrium, MASV about the undeformed
    geometry)."""
    failing = [c for c in res.checks if c.id == "V8" and not c.passed and c.quantity.endswith(" magnitude")
               and "/" in c.quantity]
    if not failing:
        return
    Hf = frequency_response(_all_modes_dynamic(model), f, ins, outs)
    H0 = None
    for c in failing:
        o_name, i_name = c.quantity[: -len(" magnitude")].split("/")
        i, o = ins.index(i_name), outs.index(o_name)
        db, deg, _ = response_differences(Hf[:, o, i], He[:, o, i], tol.V8_DYNAMIC_RANGE_DB)
        msg = (f"V8 {o_name}/{i_name}: {c.error:.2f} dB with f_c = {model.cutoff_hz:g} Hz; with every computed mode "
               f"dynamic ({model.modal.n_modes} modes, residual static) {db:.2f} dB / {deg:.2f} deg")
        if db <= tol.V8_MAG_DB:
            msg += ": the quasi-static treatment of the modes above f_c (inertia, gravity and thrust neglected) is the cause"
        elif unloaded is not None:
            if H0 is None:
                m0, ex0 = unloaded()
                H0 = (frequency_response(m0, f, ins, outs), _exudyn_response(ex0, f, ins, outs))
            db0, deg0, _ = response_differences(H0[0][:, o, i], H0[1][:, o, i], tol.V8_DYNAMIC_RANGE_DB)
            msg += (f"; with gravity and thrust switched off in both models {db0:.2f} dB / {deg0:.2f} deg"
                    + (": the loads are the cause (Exudyn linearises about the loaded equilibrium, MASV about the "
                       "undeformed geometry with only the load terms of SPEC 4.2)" if db0 <= tol.V8_MAG_DB else
                       ": the cause is elsewhere"))
        res.findings.append(msg)


def _v9(model, ex, hw, st, res: CaseResult):
    from multibody.simulate import simulate

    name = st.step_actuator or hw.actuators[0].name
    eng = next(a.engine for a in hw.actuators if a.name == name)
    amp = st.step_amplitude
    sim = simulate(ex, {name: (lambda t, a=amp: a)}, st.step_duration, st.step_h)
    t = np.asarray(sim.time)
    outs = [sig.actuator_signal("x_a", name), sig.beta(eng, "pitch"), sig.actuator_signal("f", name)]
    sub = model.ss[[model.ss.output_labels.index(o) for o in outs], model.ss.input_labels.index(sig.command(name))]
    lin = control.forced_response(sub, T=t - t[0], U=amp * np.ones_like(t))
    y_m = np.atleast_2d(lin.outputs)
    y_e = [np.asarray(sim.x_a[name]), np.asarray(sim.beta_pitch[eng]), np.asarray(sim.f[name])]
    checks = []
    for k, (label, unit) in enumerate((("x_a", "m"), ("beta_pitch", "rad"), ("f", "N"))):
        ye = y_e[k] - y_e[k][0]            # deviation from the static equilibrium
        e = rms_of_peak(y_m[k], ye)
        checks.append(bound_check("V9", f"step {amp:g} A on {name}: {label} RMS error / peak", "1", e, "ratio",
                                      tol.V9_RMS_OF_PEAK, "MASV linear", f"Exudyn nonlinear (h {st.step_h:g} s)",
                                      value=float(np.max(np.abs(ye))), reference=float(np.max(np.abs(y_m[k]))),
                                      note=f"peak {np.max(np.abs(y_m[k])):.4g} {unit}; {t.size} samples over {st.step_duration:g} s"))
        if k == 0:
            res.figures["step"] = plots.step({"MASV linear": (t, y_m[k]), "Exudyn nonlinear": (t, ye)},
                                             f"step {amp:g} A on {name}", "x_a, m")
        if k == 2:
            res.figures["step_force"] = plots.step({"MASV linear": (t, y_m[k]), "Exudyn nonlinear": (t, ye)},
                                                   f"step {amp:g} A on {name}: actuator force", "f, N")
    res.checks += checks
    res.settings["exudyn_realtime_factor"] = float(sim.realtime_factor)
    failing = [k for k, c in enumerate(checks) if not c.passed]
    if failing:
        # the static partition's share: the same comparison with every computed mode dynamic
        full = _all_modes_dynamic(model)
        sub = full.ss[[full.ss.output_labels.index(o) for o in outs], full.ss.input_labels.index(sig.command(name))]
        y_f = np.atleast_2d(control.forced_response(sub, T=t - t[0], U=amp * np.ones_like(t)).outputs)
        for k in failing:
            e = rms_of_peak(y_f[k], y_e[k] - y_e[k][0])
            res.findings.append(
                f"V9 {outs[k]}: {checks[k].error:.4f} of peak with f_c = {model.cutoff_hz:g} Hz; with every "
                f"computed mode dynamic in MASV {e:.4f}: the step excites undamped modes above f_c that MASV "
                f"treats as static (zeta = 0)" + ("" if e <= tol.V9_RMS_OF_PEAK else "; the partition is not the whole cause"))


def _v10(modal, acts, st, f_ref, K_ac, res: CaseResult):
    """Pendulum frequencies against the cutoff, with and without the exact residual."""
    err_r, err_t = [], []
    for fc in st.cutoffs_hz:
        for resid, store in ((True, err_r), (False, err_t)):
            mdl = build_masv(modal, acts, cutoff_hz=fc, residual=resid)
            fp = pendulum_modes(mdl, modal.n_rigid).frequencies_hz
            store.append(float(np.max(np.abs(fp / f_ref - 1))))
    mono = all(b <= a * (1 + tol.V10_MONOTONE_SLACK) + 1e-15 for a, b in zip(err_r, err_r[1:]))
    better = all(r <= t * (1 + tol.V10_MONOTONE_SLACK) + 1e-15 for r, t in zip(err_r, err_t))
    table = ", ".join(f"{fc:g} Hz: {r:.2e} / {t:.2e}" for fc, r, t in zip(st.cutoffs_hz, err_r, err_t))
    res.checks.append(flag_check("V10", "pendulum-frequency error (vs full FEM) does not grow with the cutoff (exact residual)",
                                 mono, "full FEM", "MASV with residual", note=table))
    res.checks.append(flag_check("V10", "the exact residual is at least as accurate as truncation at every cutoff",
                                 better, "MASV without residual", "MASV with residual", note=table))
    res.checks.append(bound_check("V10", f"pendulum frequencies at the largest cutoff {st.cutoffs_hz[-1]:g} Hz (with residual)",
                                  "1", err_r[-1], "relative", tol.V6_REL, "full FEM", "MASV with residual"))
    if not (mono and better):
        fp = pendulum_modes(build_masv(modal, acts, cutoff_hz=None, residual=True), modal.n_rigid).frequencies_hz
        floor = float(np.max(np.abs(fp / f_ref - 1)))
        cause = ("the quasi-static treatment of the computed modes above the cutoff is the cause (their inertia and, "
                 "under load, their gravity and thrust terms are neglected: paper Section 4, SPEC 4.2)"
                 if floor < 0.1 * min(err_r) else
                 "the error stays even then: the residual flexibility or the reference is the cause")
        res.findings.append(f"V10: the pendulum error with the exact residual does not fall monotonically ({table}); "
                            f"with every computed mode dynamic (only the residual static) it is {floor:.2e}: {cause}")
    res.tables["cutoff_convergence"] = {"columns": ["cutoff Hz", "max pendulum error, with residual", "without residual"],
                                        "rows": [[fc, r, t] for fc, r, t in zip(st.cutoffs_hz, err_r, err_t)]}
    from matplotlib.figure import Figure
    fig = Figure(figsize=(6.5, 4), layout="constrained")
    ax = fig.subplots()
    ax.semilogy(st.cutoffs_hz, np.maximum(err_r, 1e-16), "o-", label="with exact residual")
    ax.semilogy(st.cutoffs_hz, np.maximum(err_t, 1e-16), "s--", label="truncated (no residual)")
    ax.set_xlabel("cutoff frequency f_c, Hz")
    ax.set_ylabel("max relative error of pendulum frequencies")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend()
    ax.set_title("V10: convergence with the cutoff")
    res.figures["cutoff_convergence"] = fig
