"""Structural damping, defined once on the FE structure and exact in both formulations (SPEC 4.4).

Damping is a property of the structure, not of a basis.  The default model is stiffness
proportional::

    C = beta K_struct,        beta = 2 zeta_ref / (2 pi f_ref)        (s)

so that a mode at the reference frequency ``f_ref`` has the target ratio ``zeta_ref``.  The FE
system's stiffness ``K = S^T K_struct S`` (SPEC 6.3) is the structure's alone (the gimbal angles
carry none), so the system modes ``K phi = omega^2 M phi`` (engines free on their gimbals) are
classically damped by ``C = beta K`` **exactly**, whatever the engines' mass:

    Phi^T C Phi = beta diag(omega_k^2)   ->   zeta_k = beta omega_k / 2,

0 for the gimbal modes (``omega = 0``; their damping is the gimbal damper ``D_n``, which MASV adds
as ``psi_tilde^T D_n psi_tilde``, SPEC 4.2).  The Exudyn Craig-Bampton body gets the same matrix in
its own basis ``T``: ``C_red = T^T C T = beta K_red``.  The two formulations then carry the same
physical damping, equal up to the Craig-Bampton truncation.

Why there is no Rayleigh mass term here.  ``C = alpha M_struct + beta K_struct`` with the mass term on
the *structure only* (never the engines) is NOT classically damped on the system modes: ``M`` holds
the engines' rigid mass (``M = S^T M_s S + sum_e T_e^T M_e T_e``), so ``Phi^T (S^T M_s S) Phi =
I - Phi^T (sum_e T_e^T M_e T_e) Phi`` has off-diagonal entries of the order of the engines' modal
mass fraction (on the single-engine case most of the modal mass of the low modes is the engine's),
and modal ratios ``alpha / (2 omega_k)`` would be an approximation, not exact.  A mass term on the
whole of ``M`` (engines included) would be exact but damps the rigid engines' absolute motion,
which is not structural damping.  The option is therefore not offered; :func:`mass_term_coupling`
measures the off-diagonal part for a given system.

The constant modal ratio (``model = "modal"``, every elastic system mode the same ``zeta``, e.g.
``masv margins --zeta 0.01``) stays for design work.  It has no exact multibody counterpart: the
Exudyn body then damps its own Craig-Bampton modes (clamped-interface modes of the structure
without engines) with that ratio, a different damping matrix.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from masv.validation import ValidationError

#: The damping models (module docstring).
MODELS = ("stiffness", "modal")
#: ``f_ref_hz`` value that names the lowest MASV load-resonance frequency (SPEC 4.3).
LOAD_RESONANCE = "load_resonance"
#: SPEC 4.1 / paper default ratio: 0.5 %.
DEFAULT_ZETA = 0.005


def _is_number(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def _shown(v) -> str:
    kind = {bool: "a boolean", str: "a string", list: "an array", dict: "a table", int: "an integer",
            float: "a float"}.get(type(v), type(v).__name__)
    return f"{v!r} ({kind})"


@dataclass(frozen=True)
class StructuralDamping:
    """Damping of the FE structure (SPEC 4.4, module docstring).

    Parameters
    ----------
    model : {"stiffness", "modal"}
        ``"stiffness"``: ``C = beta K_struct`` (exact in MASV and Exudyn); ``"modal"``: a constant
        ratio ``zeta`` on every elastic system mode (design option, no exact multibody counterpart).
    zeta : float
        Target ratio (1) at ``f_ref_hz`` (stiffness model) or the constant ratio (modal model); in
        [0, 1).  ``0`` is an undamped structure.
    f_ref_hz : float or "load_resonance"
        Reference frequency, Hz, of the stiffness model: a positive number or ``"load_resonance"``
        (the lowest load-resonance frequency of MASV, SPEC 4.3, which does not depend on the
        damping).  Ignored by the modal model.
    """

    model: str = "stiffness"
    zeta: float = DEFAULT_ZETA
    f_ref_hz: object = LOAD_RESONANCE

    def __post_init__(self):
        w = "analysis.damping"
        if not isinstance(self.model, str) or self.model not in MODELS:
            raise ValidationError(f"{w}.model", f"expected one of {list(MODELS)}, got {_shown(self.model)}"
                                  + ("; a Rayleigh mass term is not offered: with the engines' mass outside it the "
                                     "system modes are not classically damped (fem_models.damping)"
                                     if isinstance(self.model, str) and "rayleigh" in self.model.lower() else ""))
        z = self.zeta
        if not _is_number(z) or not math.isfinite(z) or not 0 <= z < 1:
            raise ValidationError(f"{w}.zeta", f"expected a damping ratio, a finite number in [0, 1), got {_shown(z)}")
        object.__setattr__(self, "zeta", float(z))
        f = self.f_ref_hz
        if isinstance(f, str):
            if f != LOAD_RESONANCE:
                raise ValidationError(f"{w}.f_ref_hz", f"expected a frequency in Hz or {LOAD_RESONANCE!r}, got {_shown(f)}")
        elif not _is_number(f) or not math.isfinite(f) or not f > 0:
            raise ValidationError(f"{w}.f_ref_hz", f"expected a finite positive frequency in Hz or {LOAD_RESONANCE!r}, "
                                                    f"got {_shown(f)}")
        else:
            object.__setattr__(self, "f_ref_hz", float(f))

    @property
    def exact(self) -> bool:
        """True when the multibody model can carry exactly the same damping (stiffness model)."""
        return self.model == "stiffness"

    @property
    def needs_load_resonance(self) -> bool:
        return self.model == "stiffness" and self.f_ref_hz == LOAD_RESONANCE and self.zeta > 0

    def resolve(self, load_resonance_hz: float | None = None) -> "ResolvedDamping":
        """The coefficients, with ``f_ref = load_resonance_hz`` when the reference is the load
        resonance (``load_resonance_hz`` is then required)."""
        if self.model == "modal":
            return ResolvedDamping(self, beta=0.0, f_ref_hz=None)
        f = self.f_ref_hz
        if f == LOAD_RESONANCE:
            if self.zeta == 0:
                return ResolvedDamping(self, beta=0.0, f_ref_hz=None)
            if load_resonance_hz is None or not math.isfinite(load_resonance_hz) or not load_resonance_hz > 0:
                raise ValidationError("analysis.damping.f_ref_hz",
                                      f"the load resonance is needed as reference frequency, got {load_resonance_hz!r}")
            f = float(load_resonance_hz)
        return ResolvedDamping(self, beta=stiffness_coefficient(self.zeta, f), f_ref_hz=f)


@dataclass(frozen=True)
class ResolvedDamping:
    """A :class:`StructuralDamping` with its coefficients: ``beta`` (s) of ``C = beta K_struct``
    (0 for the modal model) and the reference frequency used (Hz, None when not needed)."""

    spec: StructuralDamping
    beta: float
    f_ref_hz: float | None

    def modal_ratios(self, omega) -> np.ndarray:
        """Ratios of the system modes (K,): ``beta omega / 2`` exactly (stiffness model) or the
        constant ``zeta`` (modal model); 0 for the gimbal modes (``omega = 0``)."""
        omega = np.asarray(omega, float)
        if self.spec.model == "modal":
            return np.where(omega > 0, self.spec.zeta, 0.0)
        return 0.5 * self.beta * omega

    def describe(self) -> str:
        if self.spec.model == "modal":
            return (f"constant modal zeta = {self.spec.zeta:g} on every elastic mode (design option: not exactly "
                    "reproducible in the multibody model, whose body damps its own Craig-Bampton modes)")
        if self.beta == 0:
            return "undamped structure (zeta = 0)"
        return (f"stiffness-proportional C = beta K_struct, beta = {self.beta:.6g} s "
                f"({100 * self.spec.zeta:g} % at {self.f_ref_hz:.4g} Hz"
                + (", the lowest load resonance" if self.spec.f_ref_hz == LOAD_RESONANCE else "") + ")")


def stiffness_coefficient(zeta_ref: float, f_ref_hz: float) -> float:
    """``beta = 2 zeta_ref / (2 pi f_ref)`` (s): the ratio of ``C = beta K`` is ``beta omega / 2``."""
    return 2.0 * float(zeta_ref) / (2.0 * math.pi * float(f_ref_hz))


def damping_from_dict(value, where: str = "analysis.damping") -> StructuralDamping:
    """``{ model = "stiffness", zeta = 0.005, f_ref_hz = "load_resonance" }`` (every key optional)."""
    if isinstance(value, StructuralDamping):
        return value
    if not isinstance(value, dict):
        raise ValidationError(where, f"expected a table {{ model = ..., zeta = ..., f_ref_hz = ... }}, got {_shown(value)}")
    unknown = sorted(set(value) - {"model", "zeta", "f_ref_hz"})
    if unknown:
        raise ValidationError(f"{where}.{unknown[0]}", "unknown key; expected model, zeta, f_ref_hz")
    try:
        return StructuralDamping(**value)
    except ValidationError as exc:
        raise ValidationError(f"{where}.{exc.field.rsplit('.', 1)[-1]}", exc.message) from exc


def mass_term_coupling(system, Phi) -> float:
    """Largest off-diagonal ``|Phi^T M_struct Phi|_jk / sqrt(d_j d_k)`` of the structure's mass on
    the system modes ``Phi`` (nq, K): how far a Rayleigh mass term on the structure only would be
    from classical damping (0 would be exact; module docstring)."""
    Ms = system.S.T @ system.mesh.M @ system.S
    X = np.asarray(Phi.T @ (Ms @ Phi))
    d = np.sqrt(np.abs(np.outer(np.diag(X), np.diag(X))))
    off = np.abs(X) / np.where(d > 0, d, 1.0)
    np.fill_diagonal(off, 0.0)
    return float(off.max())
