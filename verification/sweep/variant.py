"""The structural variant a sweep shares with its workers, and one sample's MASV model from it.

The FEM and its modal data are computed once (:func:`structural_variant`, through
``verification.formulations.build``) and sent to the workers once; every sample then only
modifies the modal data and the actuator parameters and assembles MASV, because none of the
swept parameters needs a new FEM:

* under a load-stiffness scale ``s`` the cutoff follows the structure, ``f_c -> sqrt(s) f_c``:
  the same modes stay dynamic (with a fixed f_c, s = 1.8 put the core stage's actuator-attachment
  modes above f_c and the rebuilt worst samples failed V6 at 1.03-1.11e-3 against 1e-3);
* actuator parameters, the cutoff ``f_c`` and the elastic-mode damping ratio enter MASV only;
* thrust enters only the follower-thrust term of ``K_tilde`` (SPEC 4.2, Eq. 30) through the
  engines' ``F_T``: the FE modes are computed with the engines free and unloaded;
* the **load-stiffness scale** ``s`` multiplies the elastic structure stiffness ``K -> s K``
  (Young's modulus ``E -> s E`` of the structure's one material; the gimbal angles carry no
  stiffness in the FE system, ``fem_models.system``, and the gimbal springs ``K_n`` are added in
  MASV, not here).  With ``M`` unchanged the generalised eigenproblem ``s K phi = w^2 M phi`` has
  the same mass-normalised shapes ``phi`` with ``w^2 -> s w^2``, so:

      omega_k -> sqrt(s) omega_k        gamma, psi_beta, psi_0, phi_0 unchanged
      R_res   -> R_res / s              S_res -> S_res / s
      (R_res = C_BB - sum_k gamma_k gamma_k^T / omega_k^2 and C_BB = B^T K^+ B both scale 1/s)
      the 2 n_e gimbal modes (omega = 0, the null space of K) unchanged; constant modal zeta unchanged.

  Hence ``C_s -> C_s / s`` and the load stiffness ``K_s = 1/C_s -> s K_s`` (paper Eq. 52); the
  mode partition at ``f_c`` uses the scaled frequencies.  The stiffness-proportional damping of
  SPEC 4.4 would change ``zeta_k`` with ``sqrt(s)``; the embedded cases use constant modal ``zeta``,
  which does not change.  ``tests/test_sweep_scaling.py`` compares this with a FEM rebuilt with
  ``E`` scaled by ``s``.  For the simplex case (one rigid mode, ``R_res = 1/K_L``) it is
  ``K_L -> s K_L``.
"""
from __future__ import annotations

import math

import dataclasses
from dataclasses import dataclass

import numpy as np

from masv.model import build_masv


@dataclass(frozen=True)
class Variant:
    """The shared data of one structural variant: what every sample starts from.

    ``modal`` is the ``masv.modal_data.ModalData`` (numpy arrays), ``actuators`` the nominal
    ``ActuatorParams`` by actuator name, ``cutoff_hz`` / ``residual`` the case's MASV settings
    (``cutoff_hz=None``: every mode dynamic, the simplex form)."""

    case_name: str
    kind: str
    modal: object
    actuators: dict
    cutoff_hz: float | None
    residual: bool
    #: the case's MASV static condensation and Kelvin-Voigt static modes (as ``formulations.build``
    #: makes them, so that a sample and its rebuilt worst case are the same model)
    condensation: str = "paper"
    damped_static: bool = False
    #: the case's structural damping (``fem_models.damping.StructuralDamping``): a sample that changes
    #: the structure re-resolves it as the rebuilt case does (beta from the sample's load resonance)
    damping: object = None


def structural_variant(case, settings, progress=None) -> Variant:
    """Build the FEM and modal data of ``case`` once (simplex: the one-rigid-mode modal data)."""
    if case.kind == "simplex":
        from masv.simplex import simplex_modal_data
        act, load = case.simplex
        modal = simplex_modal_data(load)
        return Variant(case.name, case.kind, modal, {modal.actuator_names[0]: act}, None, True)
    from ..cases import condensation_of
    from ..formulations import build, static_damping_of

    f = build(case, settings, exudyn=False, kinematics=False, progress=progress)
    return Variant(case.name, case.kind, f.modal, dict(f.actuator_params), settings.cutoff_hz, settings.residual,
                   condensation_of(settings, f.hardware), static_damping_of(f.modal, settings) is not None,
                   settings.damping)


def scale_structure_stiffness(modal, s: float):
    """Modal data of the structure with its elastic stiffness times ``s`` (module docstring)."""
    if s == 1.0:
        return modal
    return dataclasses.replace(modal, omega=modal.omega * np.sqrt(s),
                               R_res=None if modal.R_res is None else modal.R_res / s,
                               S_res=None if modal.S_res is None else modal.S_res / s)


def apply(variant: Variant, params, values) -> tuple:
    """``(modal, actuators, cutoff_hz)`` of one sample: ``params`` (spec Parameters) with ``values``."""
    modal, acts, cutoff = variant.modal, dict(variant.actuators), variant.cutoff_hz
    nominal = dict(variant.actuators)
    thrust = {}
    for p, v in zip(params, values):
        v = float(v)
        if p.kind == "actuator":
            for name in ([p.target] if p.target else list(acts)):
                x = v * getattr(nominal[name], p.field) if p.relative else v
                acts[name] = acts[name].replace(**{p.field: x})
        elif p.kind == "thrust":
            for e in modal.engines:
                if not p.target or e.name == p.target:
                    thrust[e.name] = v * e.thrust if p.relative else v
        elif p.kind == "load_stiffness_scale":
            modal = scale_structure_stiffness(modal, v)
            if cutoff is not None:      # the cutoff follows the structure: the same modes dynamic (the
                cutoff = cutoff * math.sqrt(v)   # attachment modes stay above f_c in the rebuilt E -> s E FEM too)
        elif p.kind == "zeta":
            modal = dataclasses.replace(modal, zeta=np.where(modal.omega > 0, v, 0.0))
        elif p.kind == "cutoff_hz":
            cutoff = v * cutoff if p.relative else v
    if thrust:
        modal = dataclasses.replace(modal, engines=tuple(
            dataclasses.replace(e, thrust=thrust.get(e.name, e.thrust)) for e in modal.engines))
    return modal, acts, cutoff


def sample_model(variant: Variant, params, values):
    """The MASV model of one sample (``masv.model.build_masv``, as ``masv margins`` builds it)."""
    from masv.analysis import load_resonance_frequencies_hz

    from ..formulations import stiffness_beta

    modal, acts, cutoff = apply(variant, params, values)
    spec = variant.damping
    if spec is not None and spec.model == "stiffness" and not any(p.kind == "zeta" for p in params):
        # C = beta K of the sample's structure, resolved as formulations.damped resolves the rebuilt case's
        f_ref = None
        if spec.needs_load_resonance:
            und = build_masv(dataclasses.replace(modal, zeta=np.zeros_like(modal.zeta)), acts, cutoff_hz=cutoff,
                             residual=variant.residual, condensation=variant.condensation)
            f_ref = float(np.min(load_resonance_frequencies_hz(und)))
        modal = dataclasses.replace(modal, zeta=spec.resolve(f_ref).modal_ratios(modal.omega))
    # a sample keeps its C = beta K unless it sets a constant zeta (then no Kelvin-Voigt static modes)
    beta = stiffness_beta(modal) if variant.damped_static else None
    return build_masv(modal, acts, cutoff_hz=cutoff, residual=variant.residual, condensation=variant.condensation,
                      structural_beta=beta)
