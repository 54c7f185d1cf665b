"""One validation pass before any computation.

Every command of the ``masv`` command line calls :func:`check_args` on its options and
:func:`check_case` on each case it will run, before the first mesh, eigen-solution or time step.
Both raise :class:`masv.validation.ValidationError` naming the field as the user writes it
(``[analysis].step_h``, ``[quick].maxh``, ``hardware.structure.params.arm_depth``, ``--f-min``) and
what was expected; the command line turns that into exit 2.

What is checked here, beyond the per-field rules of the loaders (``Analysis``, the hardware
dataclasses):

- bounds that depend on other fields: ``step_h`` below ``step_duration``, the cutoff above the V8
  band, the V8 eigenvalue limit not above the cutoff, the requested modes below the number of
  degrees of freedom of the mesh, the V9 step actuator;
- resources, refused with the estimate in the message: the FE mesh from ``maxh``
  (``fem_models.structures.estimate_mesh``, from the structure's parts without meshing), the number of V9 time steps, the
  number of frequencies;
- the structure generator and its parameters (a misspelt name is found now, not after minutes);
- command-line options with the same rules as the TOML fields they stand for (``--zeta``).

:func:`suspicious` returns the physically suspicious but valid inputs as warning findings for the
report (thrust pointing away from the structure, an overdamped servovalve, an engine lighter than
1 kg, attach points far from the structure).

Library code: no printing.
"""
from __future__ import annotations

import math
import os

import numpy as np

from fem_models.structures import estimate_mesh
from masv.validation import ValidationError

from .cases import Case, check_zeta
from .checks import Finding

# -- resource limits (stated, with the measurements behind them) ------------------------------

#: Largest FE model accepted.  Measured on the 2-core project machine: 121,776 DoF (core_stage,
#: maxh 0.1 m) take 14 s and 1.1 GB to mesh and assemble alone; the eigen-solution, the exact
#: residual's factorisation and the Exudyn Craig-Bampton reduction grow faster than the DoF count.
MAX_FE_DOFS = 150_000
#: Largest number of V9 time steps (Exudyn): ~250 steps/s measured on core-stage-ambient at
#: h = 1e-4 s, so 100,000 steps are about 7 minutes of the run.
MAX_TIME_STEPS = 100_000
#: Largest frequency grid (V8 ``n_freq``, ``masv frf -n``).
MAX_FREQUENCIES = 100_000
#: Largest number of FEM or Craig-Bampton modes (shift-invert Lanczos: 200 modes of a 25,671-DoF
#: mesh took 22.6 s; the cost grows with the square of the number of modes).
MAX_MODES = 2_000
#: An attach point this far (m) from its engine's gimbal is reported as suspicious when no mesh
#: is at hand (an RS-25 TVC actuator attaches within about 1 m of the gimbal).
ATTACH_FAR_FROM_GIMBAL_M = 3.0
#: With a mesh: an attach point this far (m) outside the bounding box of the mesh nodes.
ATTACH_OFF_MESH_M = 0.05
#: An engine lighter than this (kg) is reported as suspicious.
MIN_ENGINE_MASS_KG = 1.0


# -- the case ----------------------------------------------------------------------------------

def _check_structure(hw) -> None:
    """What the hardware reader cannot know: a case needs a structure with gimbal and actuator
    patches (the generator names and parameters are checked when the hardware is read), and the
    netgen grading must lie in (0, 1]."""
    spec = hw.structure
    where = "hardware.structure"
    if spec.imported:
        return
    if spec.generator == "cantilever_box":
        raise ValidationError(f"{where}.generator", "'cantilever_box' builds no gimbal or actuator patches; "
                                                    "a case with engines needs 'single_engine' or 'core_stage'")
    g = spec.params.get("grading")
    if g is not None and not 0 < g <= 1:
        raise ValidationError(f"{where}.params.grading", f"expected a netgen mesh grading in (0, 1], got {g!r}")


def check_case(case: Case, quick: bool) -> None:
    """Every bound of ``case`` with the settings of the run (``quick``) that depends on more than
    one field, and the resources it will need; raises :class:`ValidationError`.

    The table named in the message is the one the value comes from: ``[quick]`` when the quick
    settings override it."""
    st = case.settings(quick)
    src = lambda name: "[quick]" if quick and name in case.quick else "[analysis]"   # noqa: E731
    if case.kind == "simplex":
        check_simplex(*case.simplex)    # no mesh, modes or time steps: the closed forms must exist
        return
    hw = case.hardware
    if not st.step_h < st.step_duration:
        raise ValidationError(f"{src('step_h')}.step_h",
                              f"expected a time step below {src('step_duration')}.step_duration = {st.step_duration:g} s, "
                              f"got {st.step_h:g} s")
    n_steps = st.step_duration / st.step_h
    if n_steps > MAX_TIME_STEPS:
        raise ValidationError(f"{src('step_h')}.step_h",
                              f"{st.step_duration:g} s in steps of {st.step_h:g} s is {n_steps:,.0f} Exudyn time steps "
                              f"(about {n_steps / 250 / 60:,.0f} min at the measured 250 steps/s); the limit is "
                              f"{MAX_TIME_STEPS:,}: expected step_h >= {st.step_duration / MAX_TIME_STEPS:.3g} s")
    if st.n_freq > MAX_FREQUENCIES:
        raise ValidationError(f"{src('n_freq')}.n_freq", f"expected at most {MAX_FREQUENCIES:,} frequencies, got {st.n_freq:,}")
    if st.cutoff_hz < st.band_hz[1]:
        raise ValidationError(f"{src('cutoff_hz')}.cutoff_hz",
                              f"expected a cutoff at or above the V8 band's upper edge {src('band_hz')}.band_hz = "
                              f"{list(st.band_hz)} Hz (modes inside the compared band must be dynamic), got {st.cutoff_hz:g} Hz")
    if st.eig_max_hz > st.cutoff_hz:
        raise ValidationError(f"{src('eig_max_hz')}.eig_max_hz",
                              f"expected at most the cutoff {src('cutoff_hz')}.cutoff_hz = {st.cutoff_hz:g} Hz "
                              f"(closed-loop eigenvalues above it are quasi-static in MASV), got {st.eig_max_hz:g} Hz")
    for name in ("fem_modes", "cb_modes"):
        v = getattr(st, name)
        if v > MAX_MODES:
            raise ValidationError(f"{src(name)}.{name}", f"expected at most {MAX_MODES:,} modes, got {v:,}")
    _check_structure(hw)
    for a in hw.actuators:
        check_actuator_rates(a.params, f"hardware.actuators[{a.name}]")
    if hw.structure.imported:                  # the file's size, not an estimate
        from fem_models.io.assemble import imported_dofs
        from fem_models.io.interface import load_interface
        if hw.structure.file.endswith(".toml"):   # the interface and the files it names, before any work
            interface = load_interface(hw.structure.file)
            for key, path in interface.model.items():
                if not path.is_file():
                    raise ValidationError(f"{hw.structure.file}:model.{key}", f"file not found: {path}")
            if interface.names.get("component") == "craig-bampton":
                from fem_models.io.cb_mesh import modes_used
                _check_component_modes(st, src, hw, modes_used(interface), len(interface.patches), hw.structure.file)
        else:
            from fem_models.io.cb_mesh import stored_component
            comp = stored_component(hw.structure.file)
            if comp is not None:                  # a component's mesh: its modal DoF, not a quarter of its DoF
                _check_component_modes(st, src, hw, *comp, hw.structure.file)
                return
        n = imported_dofs(hw.structure.file)
        if n is not None:
            _check_mode_counts(st, src, hw, n, f"the imported model ({n:,} DoF)")
        return
    maxh = st.maxh if st.maxh is not None else hw.structure.maxh
    where_h = f"{src('maxh')}.maxh" if st.maxh is not None else "hardware.structure.maxh"
    est = estimate_mesh(hw, maxh)
    if est.n_dofs > MAX_FE_DOFS:
        raise ValidationError(where_h, f"a mesh size of {maxh:g} m gives about {est.n_dofs:,} FE degrees of freedom "
                                       f"and {est.bytes / 1e9:,.1f} GB for the FEM matrices and their factorisation "
                                       f"(estimated from the structure's parts without meshing, good to a factor 1.5); "
                                       f"the limit is {MAX_FE_DOFS:,} DoF: expected a larger maxh")
    _check_mode_counts(st, src, hw, est.n_dofs, f"a mesh of about {est.n_dofs:,} DoF at maxh = {maxh:g} m")


def _check_component_modes(st, src, hw, n_q: int, n_patches: int, source: str) -> None:
    """A Craig-Bampton component (fem_models.io.cb_mesh) has as many interior DoF as the ``n_q``
    modes it carries, and its FE system the patches' 6 each besides: Exudyn's fixed-interface modes
    and the FE modes must be fewer."""
    n_rigid = 2 * len(hw.engines) + (6 if hw.boundary == "free" else 0)
    n_sys = 6 * (n_patches - (1 if hw.boundary == "clamped" else 0)) + n_q + 2 * len(hw.engines)
    for name, v, limit, what in (("cb_modes", st.cb_modes, n_q - 1, f"the component's {n_q} modal DoF"),
                                 ("fem_modes", st.fem_modes, n_sys - n_rigid - 1,
                                  f"its FE system of {n_sys} DoF with {n_rigid} gimbal/rigid modes")):
        if v > limit:
            raise ValidationError(f"{src(name)}.{name}", f"{v} modes are too many for the Craig-Bampton component "
                                                         f"{source} ({what}): expected at "
                                                         f"most {max(limit, 0)}")


def _check_mode_counts(st, src, hw, n_dofs: int, what: str) -> None:
    n_rigid = 2 * len(hw.engines) + (6 if hw.boundary == "free" else 0)
    for name in ("fem_modes", "cb_modes"):
        v = getattr(st, name)
        if v + n_rigid > n_dofs // 4:
            raise ValidationError(f"{src(name)}.{name}",
                                  f"{v} modes (plus {n_rigid} {'gimbal' if hw.boundary == 'clamped' else 'gimbal and rigid-body'} modes) are too many for {what}: "
                                  f"expected at most {max(n_dofs // 4 - n_rigid, 0)}")


#: Characteristic angular frequencies (rad/s) of a TVC actuator and its load outside this range
#: are refused as numerically meaningless (a moment arm of 1e150 m overflows the state matrices).
OMEGA_RANGE = (1e-6, 1e8)


def check_simplex(actuator, load, where: str = "simplex") -> None:
    """The simplex actuator and load (paper Section 2) give finite, positive closed forms.

    Eqs. 9-10 need ``K_T R^2 + K_n > 0`` and ``K_L R^2 + K_n > 0`` (a statically stable pendulum;
    ``K_T`` the series spring of ``K_L`` and ``K_ac``); the pendulum and load-resonance frequencies,
    the valve bandwidth ``omega_v``, the washout ``1/tau_d`` and the position-loop gain
    ``k_v k_fb / A_p`` must lie in :data:`OMEGA_RANGE`."""
    lo, hi = OMEGA_RANGE
    with np.errstate(over="ignore", invalid="ignore"):
        K_T = 1.0 / (1.0 / load.K_L + 1.0 / actuator.K_ac)
        for name, spring in (("pendulum (K_T R^2 + K_n)", K_T * load.R * load.R + load.K_n),
                             ("load resonance (K_L R^2 + K_n)", load.K_L * load.R * load.R + load.K_n)):
            if not (math.isfinite(spring) and spring > 0):
                raise ValidationError(f"{where}.load", f"the {name} stiffness is {spring:.4g} N m/rad: expected a "
                                                       "finite positive value (a statically stable pendulum, Eqs. 9-10)")
            w = math.sqrt(spring / load.J_n)
            if not lo <= w <= hi:
                raise ValidationError(f"{where}.load", f"the {name.split(' (')[0]} frequency is {w:.4g} rad/s: expected "
                                                       f"{lo:g} to {hi:g} rad/s (check J_n, R, K_L, K_n and their units)")
    check_actuator_rates(actuator, f"{where}.actuator")


def check_actuator_rates(actuator, where: str) -> None:
    """The valve bandwidth ``omega_v``, the washout ``1/tau_d`` and the position-loop gain
    ``k_v k_fb / A_p`` of an actuator lie in :data:`OMEGA_RANGE`."""
    lo, hi = OMEGA_RANGE
    with np.errstate(over="ignore", invalid="ignore"):
        for name, w in (("omega_v", actuator.omega_v), ("1/tau_d", 1.0 / actuator.tau_d),
                        ("k_v k_fb / A_p", actuator.k_v * actuator.k_fb / actuator.A_p)):
            if not (math.isfinite(w) and lo <= w <= hi):
                raise ValidationError(where, f"{name} = {w:.4g} rad/s: expected {lo:g} to {hi:g} rad/s")


# -- command-line options ----------------------------------------------------------------------

def _finite_option(name: str, v) -> float:
    if not isinstance(v, (int, float)) or isinstance(v, bool) or not math.isfinite(v):
        raise ValidationError(name, f"expected a finite number, got {v!r}")
    return float(v)


def single_case(args) -> None:
    """Commands that analyse one case refuse several ``--case`` options (never silently the last)."""
    names = getattr(args, "case", None)
    if isinstance(names, list) and len(names) > 1:
        raise ValidationError("--case", f"this command takes one case, got {len(names)}: {', '.join(names)}")


def check_args(args) -> None:
    """The options of a parsed command line, before any case is loaded or built."""
    cmd = args.command
    if cmd in ("modes", "frf", "margins", "convergence", "geometry"):
        single_case(args)
    zeta = getattr(args, "zeta", None)
    if zeta is not None:
        check_zeta("--zeta", zeta)
    if cmd == "frf":
        f_min = _finite_option("--f-min", args.f_min)
        f_max = _finite_option("--f-max", args.f_max)
        if not f_min > 0:
            raise ValidationError("--f-min", f"expected a frequency above 0 Hz (the grid is logarithmic), got {f_min:g}")
        if not f_max > f_min:
            raise ValidationError("--f-max", f"expected a frequency above --f-min = {f_min:g} Hz, got {f_max:g}")
        if not 2 <= args.n <= MAX_FREQUENCIES:
            raise ValidationError("-n", f"expected a number of frequencies from 2 to {MAX_FREQUENCIES:,}, got {args.n:,}")
    for name in ("out", "json", "into", "baselines"):
        v = getattr(args, name, None)
        if isinstance(v, str) and not v.strip():
            raise ValidationError(f"--{name}", "expected a path, got an empty string")
    into = getattr(args, "into", None)
    if into and os.path.exists(into) and not os.path.isdir(into):
        raise ValidationError("--into", f"expected a directory, {into!r} is a file")
    for d in getattr(args, "baselines", None) or ():
        if not os.path.isdir(d):
            raise ValidationError("--baselines", f"expected a directory of stored baselines, {d!r} is not one")


def check_frf_signals(case: Case, args) -> None:
    """``masv frf --input/--output``: actuator and signal names of the case, before the model is built."""
    from masv import signals as sig
    if case.kind == "simplex":
        actuators, engines = ("A1",), ("E1",)
    else:
        actuators, engines = case.hardware.actuator_names, case.hardware.engine_names
    if args.input is not None and args.input not in actuators:
        raise ValidationError("--input", f"unknown actuator {args.input!r}; actuators: {list(actuators)}")
    known = sig.output_names(actuators, engines)
    for o in args.output or ():
        if o not in known:
            raise ValidationError("--output", f"unknown output signal {o!r}; known: {known}")


# -- physically suspicious but valid input -----------------------------------------------------

def suspicious(case: Case, quick: bool = False, mesh=None) -> list[Finding]:
    """Warnings about inputs that are valid but unlikely to be meant (severity "warning").

    - **Thrust pointing away from the structure.** The thrust on the vehicle points from the engine
      toward the vehicle: along ``u0`` the gimbal lies above the engine's centre of mass
      (``u0 . (G - cg) > 0``), and the structure-side attach points lie above the gimbal
      (``u0 . (a_j - G) > 0``, averaged over the engine's actuators).  A negative value of either
      means the engine hangs on the structure's side or the thrust pushes the engine away from
      the vehicle.  (For an engine given by its nozzle the cg is placed along ``-u0`` by
      construction, so only the attach-point test can fire.)
    - **An overdamped servovalve** (``zeta_v >= 1``): allowed, but the reference valve has 0.7.
    - **An engine lighter than 1 kg.**
    - **Constant modal damping** (``analysis.damping.model = "modal"``) in a cross-verification: no
      exact multibody counterpart (SPEC 4.4).
    - **Attach points far from the structure**: with ``mesh`` (a ``StructureMesh``), farther than
      :data:`ATTACH_OFF_MESH_M` outside its nodes' bounding box; without, farther than
      :data:`ATTACH_FAR_FROM_GIMBAL_M` from the engine's gimbal.
    """
    out = []
    if case.kind == "simplex":
        act, _ = case.simplex
        if act.zeta_v >= 1:
            out.append(Finding(f"simplex.actuator.zeta_v = {act.zeta_v:g}: an overdamped servovalve (>= 1); "
                               "the reference valve has 0.7", "warning"))
        return out
    from fem_models.hardware import engine_mass_properties
    hw = case.hardware
    dmp = case.settings(quick).damping
    if not dmp.exact:
        out.append(Finding(f"analysis.damping.model = {dmp.model!r}: a constant modal ratio (zeta = {dmp.zeta:g}) has no "
                           "exact counterpart in the multibody model (its Craig-Bampton body damps its own modes); "
                           "MASV and Exudyn then differ by their damping definitions (SPEC 4.4)", "warning"))
    for e in hw.engines:
        u0 = np.asarray(e.thrust_direction)
        acts = [a for a in hw.actuators if a.engine == e.name]
        if e.mass_properties is not None:
            up = float(u0 @ (-np.asarray(e.mass_properties.cg)))
            if up < 0:
                out.append(Finding(f"engines[{e.name}]: thrust_direction {list(u0)} points from the gimbal toward the "
                                   f"engine's centre of mass (u0 . (G - cg) = {up:.3g} m < 0): the thrust would pull the "
                                   "engine away from the vehicle", "warning"))
            mass = e.mass_properties.mass
        elif e.nozzle.powerhead_mass >= MIN_ENGINE_MASS_KG:
            mass = e.nozzle.powerhead_mass          # a lower bound: the shell adds to it (no trimesh needed)
        else:
            mass = engine_mass_properties(e).mass
        if acts:
            side = float(np.mean([u0 @ (np.asarray(a.structure_point) - e.gimbal) for a in acts]))
            if side < 0:
                out.append(Finding(f"engines[{e.name}]: thrust_direction {list(u0)} points away from the structure: its "
                                   f"actuators' structure points lie on the engine's side of the gimbal (mean u0 . (a - G) = "
                                   f"{side:.3g} m < 0)", "warning"))
        if mass < MIN_ENGINE_MASS_KG:
            out.append(Finding(f"engines[{e.name}]: mass {mass:.3g} kg is below {MIN_ENGINE_MASS_KG:g} kg", "warning"))
    lo = hi = None
    if mesh is not None:
        lo, hi = np.min(mesh.nodes, axis=0), np.max(mesh.nodes, axis=0)
    for a in hw.actuators:
        if a.params.zeta_v >= 1:
            out.append(Finding(f"hardware.actuators[{a.name}]: zeta_v = {a.params.zeta_v:g}, an overdamped servovalve "
                               "(>= 1); the reference valve has 0.7", "warning"))
        p = np.asarray(a.structure_point)
        if lo is not None:
            d = float(np.linalg.norm(np.maximum(0.0, np.maximum(lo - p, p - hi))))
            if d > ATTACH_OFF_MESH_M:
                out.append(Finding(f"hardware.actuators[{a.name}].structure_point is {d:.3g} m outside the structure's "
                                   f"bounding box (more than {ATTACH_OFF_MESH_M:g} m)", "warning"))
        else:
            d = float(np.linalg.norm(p - hw.engine(a.engine).gimbal))
            if d > ATTACH_FAR_FROM_GIMBAL_M:
                out.append(Finding(f"hardware.actuators[{a.name}].structure_point is {d:.3g} m from the gimbal of "
                                   f"{a.engine} (more than {ATTACH_FAR_FROM_GIMBAL_M:g} m): far off the thrust structure?",
                                   "warning"))
    return out
