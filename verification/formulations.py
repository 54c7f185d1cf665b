"""Every formulation of one case, built once from one hardware description (SPEC Sections 4, 6, 7).

The FEM -> MASV pipeline and the FEM -> Exudyn pipeline used to be written out in the runner and
again in the command line; this module is the one place that builds them.  The runner, every
command of ``masv`` and the diagnoses all call :func:`build`.

    mesh        fem_models.mesh.StructureMesh       NGSolve Tet10 structure with its node sets
    system      fem_models.system.FESystem          engines + structure, gimbal angles independent (SPEC 6.3)
    modal       masv.modal_data.ModalData           modes + exact residual flexibility (SPEC 6.4)
    masv        masv.model.MasvModel                reduced modal state space (SPEC 4.2)
    kinematics  multibody.kinematics.GimbalKinematics   Pinocchio trees of the gimbals (SPEC 7)
    exudyn      multibody.exudyn_model.ExudynTVCModel   Craig-Bampton body, nozzles, hydraulic actuators
    linear      ExudynLinear                        full linearisation of ``exudyn`` (ODE2 + ODE1 + constraints)

The *unloaded* variant (gravity and thrust switched off, same mesh, same modes) is derived from the
same objects by :func:`unloaded`: it is what the V8 diagnosis compares when it asks whether the
loaded equilibrium explains a difference.

Library code: no printing; progress goes to the ``progress`` callback, and ``step(name)`` (a
context-manager factory, e.g. the runner's timer) wraps each stage so callers can time it.
"""
from __future__ import annotations

import contextlib
import dataclasses
import hashlib
from dataclasses import dataclass
from typing import Callable

import numpy as np

from masv.validation import ValidationError

from .cases import Analysis, Case

#: The stages of :func:`build`, in order (callers show them as "step k of N").
STAGES = ("FEM mesh", "FEM modes + exact residual", "MASV", "Exudyn model", "Exudyn linearisation")


@dataclass(frozen=True)
class ExudynLinear:
    """The Exudyn model linearised at the reference configuration with the equilibrium's preload
    (``multibody.linearize``, ``point="reference"``: the linearisation point MASV assumes).

    ``parts`` holds the second-order pieces (mass, stiffness, damping on the constraint null
    space, the ODE1 blocks) that V6/V7 use directly; ``ss`` is the named first-order
    ``control.StateSpace`` of the same matrices that V8 compares with MASV."""

    parts: object
    ss: object
    #: the same model linearised about its loaded static equilibrium (``point="equilibrium"``): only
    #: for the separately reported preload effect; ``parts``/``ss`` are at the reference configuration
    ss_equilibrium: object = None


@dataclass(frozen=True)
class Formulations:
    """The formulations of one case (fields are ``None`` for parts not asked for)."""

    case: Case
    settings: Analysis
    hardware: object
    mesh: object = None
    system: object = None
    modal: object = None
    masv: object = None
    kinematics: object = None
    exudyn: object = None
    linear: ExudynLinear | None = None
    damping: object = None              # fem_models.damping.ResolvedDamping used by both formulations
    eigen: tuple | None = None          # (w2, V): the FE eigenpairs the modal data come from (V10's mode-count study)

    @property
    def actuator_params(self) -> dict:
        """Hydraulic parameters by actuator name (``masv.params.ActuatorParams``)."""
        return {a.name: a.params for a in self.hardware.actuators}

    @property
    def actuator_stiffness(self) -> np.ndarray:
        """``K_ac`` of every actuator, N/m, in hardware order."""
        return np.array([a.params.K_ac for a in self.hardware.actuators])

    @property
    def n_cb_modes(self) -> int | None:
        """Fixed-interface eigenmodes in the Exudyn body's Craig-Bampton basis (what was built, not
        what was asked)."""
        if self.exudyn is None:
            return None
        return len(self.exudyn.metadata["fixed_interface_frequencies_hz"])

    @property
    def n_reduced_coordinates(self) -> int | None:
        """Size of the Exudyn body's whole basis (static interface modes + fixed-interface modes)."""
        if self.exudyn is None:
            return None
        return int(self.exudyn.metadata["n_modes_total"])


def _no_step(name):
    return contextlib.nullcontext()


def without_loads(hardware):
    """The same hardware with gravity and every engine's thrust switched off."""
    return dataclasses.replace(hardware, gravity=np.zeros(3),
                               engines=tuple(dataclasses.replace(e, thrust=0.0) for e in hardware.engines))


def build_masv_model(modal, hardware, settings: Analysis, *, cutoff_hz="settings", residual=None,
                     condensation=None, damped_static=None):
    """The MASV model of ``modal`` with the hardware's actuators at the case's cutoff (SPEC 4.2).

    ``cutoff_hz`` overrides the case's ``f_c`` (``None``: every computed mode dynamic, only the
    exact residual static: the diagnosis model); ``residual`` overrides the case's flag;
    ``condensation`` the case's static condensation (:func:`verification.cases.condensation_of`);
    ``damped_static`` (None: the case's ``damped_static_modes``) the Kelvin-Voigt static modes of a
    structurally damped case (:func:`static_damping_of`, beyond the paper)."""
    from masv.model import build_masv

    from .cases import condensation_of

    return build_masv(modal, {a.name: a.params for a in hardware.actuators},
                      cutoff_hz=settings.cutoff_hz if cutoff_hz == "settings" else cutoff_hz,
                      residual=settings.residual if residual is None else residual,
                      condensation=condensation or condensation_of(settings, hardware),
                      structural_beta=static_damping_of(modal, settings) if damped_static is None
                      else (static_damping_of(modal, settings, force=True) if damped_static else None))


def static_damping_of(modal, settings: Analysis, *, force: bool = False):
    """``beta`` (s) for MASV's Kelvin-Voigt static modes (:mod:`masv.model`), or None.

    On when the case's damping is stiffness-proportional (SPEC 4.4) and ``analysis.damped_static_modes``
    is true (the default; ``force`` ignores that flag).  ``beta`` is read back from the modal data the
    formulation is built from, ``2 zeta_k / omega_k`` on its elastic modes, which :func:`damped` sets
    to ``beta omega_k / 2`` exactly (modal data from elsewhere, with other ratios, give None: the
    static modes' damping is then not that of ``C = beta K``)."""
    if settings.damping.model != "stiffness" or not (settings.damped_static_modes or force):
        return None
    return stiffness_beta(modal)


def stiffness_beta(modal):
    """``beta`` (s) when ``modal``'s elastic ratios are those of ``C = beta K`` (``zeta_k = beta
    omega_k / 2`` on every elastic mode, to 1e-9), else None."""
    el = np.arange(modal.n_modes) >= modal.n_rigid
    if not np.any(el):
        return None
    b = 2 * modal.zeta[el] / modal.omega[el]
    if not np.all(np.isfinite(b)) or b[0] <= 0 or np.max(np.abs(b - b[0])) > 1e-9 * b[0]:
        return None
    return float(b[0])


def eigenmode_modal(f: Formulations):
    """``f``'s modal data from its FE eigenmodes alone, without the gimbal residual vectors (SPEC 4.6),
    with the exact residual and the case's damping: what the Green Run's describing model with its
    gimbal block node is built on (its block topology is not carried over to the vectors; with them
    a fitted bearing stiffness comes out 0.46 % low).  ``f.modal`` itself when it has no vectors."""
    if f.eigen is None or f.modal.n_residual_vectors == 0:
        return f.modal
    from fem_models.modes import mode_count_study

    w2, V = f.eigen
    md = mode_count_study(f.system, w2, V, [w2.size], gimbal_residual=False)[0]
    return damped(md, f.hardware, f.settings)[1]


def all_modes_dynamic(f: Formulations):
    """MASV with every computed mode dynamic (only the exact residual static): the diagnosis of a
    failing comparison (is the quasi-static treatment above f_c the cause?)."""
    return build_masv_model(f.modal, f.hardware, f.settings, cutoff_hz=None, residual=f.masv.partition.residual)


def damped(modal, hardware, settings: Analysis):
    """``(ResolvedDamping, modal data with its ratios)``: the case's structural damping (SPEC 4.4).

    ``modal`` is the undamped modal data.  With the reference at the load resonance, ``f_ref`` is
    the lowest load-resonance frequency of the undamped MASV model at the case's cutoff (SPEC 4.3;
    undamped eigenfrequencies, so it does not depend on the damping being defined).  The ratios are
    ``beta omega_k / 2`` exactly (stiffness model), 0 on the gimbal modes."""
    from masv.analysis import load_resonance_frequencies_hz

    spec = settings.damping
    f_ref = None
    if spec.needs_load_resonance:
        f_ref = float(np.min(load_resonance_frequencies_hz(build_masv_model(modal, hardware, settings))))
    res = spec.resolve(f_ref)
    md = dataclasses.replace(modal, zeta=res.modal_ratios(modal.omega),
                             provenance={**modal.provenance, "damping": res.describe()})
    return res, md


def build_exudyn(mesh, hardware, settings: Analysis, progress=None, damping=None, structure_body: str = "auto"):
    """The Exudyn model of ``hardware`` on ``mesh`` with the case's Craig-Bampton settings (SPEC 7)
    and the structural damping ``damping`` (a ``ResolvedDamping``; None: undamped).
    ``structure_body``: ``multibody.exudyn_model.build_exudyn_model``'s; ``"auto"`` (the default):
    the linear constant-matrix body (``multibody.linear_body``) on clamped RBE2 structures, the FFRF
    body otherwise.  The linear body moves no V6-V9 number by more than 4e-5 of its tolerance
    (docs/guide/concepts.md) and makes the linearisation ~10x and V9's simulation ~9x cheaper.

    The linear checks (V6-V9) compare this model with MASV: the Green Run's nonlinear options are
    switched off here (V12 builds its own model with them, :mod:`verification.suite.nonlinear`)."""
    from fem_models.hardware.nonlinear import Nonlinear
    from multibody.exudyn_model import build_exudyn_model

    if not hardware.nonlinear.off:
        hardware = dataclasses.replace(hardware, nonlinear=Nonlinear())
    return build_exudyn_model(mesh, hardware, n_modes=settings.cb_modes, static_modes=settings.static_modes,
                              progress=progress, structure_body=structure_body, **exudyn_damping(damping))


def exudyn_damping(damping) -> dict:
    """The keyword arguments of ``multibody.exudyn_model.build_exudyn_model`` for the structural
    damping ``damping`` (a ``ResolvedDamping``, SPEC 4.4; None: undamped): ``stiffness_damping =
    beta`` (``C_red = beta K_red``) or the modal design option ``zeta``."""
    beta = zeta = 0.0
    if damping is not None:
        if damping.spec.model == "stiffness":
            beta = damping.beta
        else:
            zeta = damping.spec.zeta
    return {"zeta": zeta, "stiffness_damping": beta}


def linearise(exudyn_model, equilibrium: bool = True) -> ExudynLinear:
    """Full linearisation of an Exudyn model (``multibody.linearize``): parts and the state space at
    the reference configuration (what MASV assumes), and with ``equilibrium`` also the state space
    about the loaded equilibrium (the preload effect, reported on its own)."""
    from multibody.linearize import linearized_parts, state_space

    parts = linearized_parts(exudyn_model, point="reference")
    ss_eq = None
    if equilibrium:
        ss_eq = state_space(linearized_parts(exudyn_model, point="equilibrium", recompute_equilibrium=False))
    return ExudynLinear(parts, state_space(parts), ss_eq)


def kinematics_of(case: Case):
    """The Pinocchio gimbal kinematics of a FEM case's hardware (no FEM needed)."""
    from multibody.kinematics import GimbalKinematics

    if case.kind != "fem":
        raise ValidationError("kind", f"case {case.name!r} is a {case.kind!r} case; this needs a FEM case")
    return GimbalKinematics(case.hardware)


def build(case: Case, settings: Analysis, *, exudyn: bool = True, kinematics: bool = True,
          progress: Callable[[str], None] | None = None, step=None) -> Formulations:
    """Build every formulation of a FEM ``case`` with ``settings`` (``case.settings(quick)``).

    Parameters
    ----------
    case : Case
        A ``kind = "fem"`` case.
    settings : Analysis
        The run's settings (mesh size, modes, cutoff, damping, Craig-Bampton modes).
    exudyn : bool
        Also build the Exudyn model and its linearisation (the expensive half).
    kinematics : bool
        Also build the Pinocchio gimbal kinematics.
    progress : callable(str), optional
        Messages from inside the long stages (meshing, eigen-solution, Craig-Bampton).
    step : callable(name) -> context manager, optional
        Wraps each stage of :data:`STAGES` (the runner times them and reports "step k of N").
    """
    from fem_models.modes import compute_modal_data
    from fem_models.structures import build_structure
    from fem_models.system import assemble_system

    if case.kind != "fem":
        raise ValidationError("kind", f"case {case.name!r} is a {case.kind!r} case; this needs a FEM case")
    step = step or _no_step
    hw = case.hardware
    with step(STAGES[0]):
        if hw.structure.imported:                         # the user's own model
            from fem_models.io.assemble import imported_structure
            mesh = imported_structure(hw.structure.file, hw)
        else:
            mesh = build_structure(hw, maxh=settings.maxh, progress=progress)
        system = assemble_system(mesh, hw)
    with step(STAGES[1]):
        modal, eigen = compute_modal_data(system, hw, n_modes=system.n_rigid + settings.fem_modes, zeta=0.0,
                                          residual=True, gimbal_residual=settings.gimbal_residual, progress=progress,
                                          return_modes=True)
    with step(STAGES[2]):
        damping, modal = damped(modal, hw, settings)
        model = build_masv_model(modal, hw, settings)
    kin = kinematics_of(case) if kinematics else None
    ex = lin = None
    if exudyn:
        with step(STAGES[3]):
            ex = build_exudyn(mesh, hw, settings, progress, damping)
        with step(STAGES[4]):
            lin = linearise(ex)
    return Formulations(case, settings, hw, mesh, system, modal, model, kin, ex, lin, damping, eigen)


def unloaded(f: Formulations) -> Formulations:
    """The same formulations with gravity and thrust switched off in BOTH models.

    Same mesh and the same modes (the FE modes do not depend on the loads: gravity and thrust
    enter MASV through ``K_tilde`` only, SPEC 4.2), MASV rebuilt from the modal data with the loads
    removed, Exudyn rebuilt on the same mesh without gravity and thrust and linearised again."""
    hw0 = without_loads(f.hardware)
    md0 = dataclasses.replace(f.modal, gravity=np.zeros(3),
                              engines=tuple(dataclasses.replace(e, thrust=0.0) for e in f.modal.engines))
    ex0 = build_exudyn(f.mesh, hw0, f.settings, damping=f.damping) if f.exudyn is not None else None
    return dataclasses.replace(f, hardware=hw0, modal=md0, masv=build_masv_model(md0, hw0, f.settings),
                               exudyn=ex0, linear=linearise(ex0, False) if ex0 is not None else None)


# -- provenance -----------------------------------------------------------------------------------

def _update(h, a) -> None:
    a = np.ascontiguousarray(a)
    h.update(str(a.dtype).encode())
    h.update(str(a.shape).encode())
    h.update(a.tobytes())


def mesh_sha256(mesh) -> str:
    """SHA-256 of what the mesh hands to both formulations: nodes, elements, the sparse M and K
    (values and pattern) and every node set with its weights.  Independent of the run and the
    machine for the same mesh."""
    h = hashlib.sha256()
    _update(h, mesh.nodes)
    for name in sorted(mesh.elements):
        h.update(name.encode())
        _update(h, mesh.elements[name])
    for mat in (mesh.M, mesh.K):
        c = mat.tocsr()
        c.sort_indices()
        for a in (c.indptr, c.indices, c.data):
            _update(h, a)
    for name in sorted(mesh.node_sets):
        ns = mesh.node_sets[name]
        h.update(name.encode())
        _update(h, ns.nodes)
        _update(h, ns.weights)
    return h.hexdigest()
