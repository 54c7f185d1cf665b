"""Static/dynamic mode partition (paper Section 4, SPEC 4.2) and the load stiffness of Eq. 52.

Modes with ``omega_k <= 2 pi f_c`` and all rigid modes are *dynamic*; the rest are *static* and
enter only through their compliance:

* ``C_s = R_res + sum_{k static} gamma_k gamma_k^T / omega_k^2`` (m x m, Eq. 52 in matrix form),
* ``S_e = S_res,e + sum_{k static} psi_tilde_e,k gamma_k^T / omega_k^2`` (3 x m, Eq. 61),
* ``K_0 = (K_ac^-1 + C_s)^-1`` (Eq. 58 in matrix form).

That is the paper's condensation (Eqs. 52-61, ``condensation="paper"``): the static modes follow the
actuator forces quasi-statically and carry no load stiffness.  ``condensation="loaded"`` (SPEC 4.5,
beyond the paper) keeps the thrust, gravity and gimbal-spring stiffness ``K_tilde`` (SPEC 4.2) on the
static modes.  With ``K_tilde`` in blocks over the dynamic (d) and static (s) sets and
``A = Omega_s^2 + K_tilde_ss`` (not symmetric: the follower thrust), the static modes follow
``eta_s = A^-1 (Gamma_s f - K_tilde_sd eta_d) = A^-1 Gamma_s f - P eta_d`` with ``P = A^-1 K_tilde_sd``:

* ``C_s = R_res + Gamma_s^T A^-1 Gamma_s``; ``Gamma_out = Gamma_d - P^T Gamma_s`` (``x_a = Gamma_out^T eta_d + C_s f``);
* ``Gamma_in = Gamma_d - K_tilde_ds A^-1 Gamma_s``; dynamic stiffness ``Omega_d^2 + K_tilde_dd - K_tilde_ds P``;
* ``beta_e = (psi_tilde_d - psi_tilde_s P) eta_d + (psi_tilde_s A^-1 Gamma_s + S_res,e) f``.

In the model (:mod:`masv.model`) the load terms are evaluated from the whole modal displacement
``eta_d + eta_s``: the engine slopes are ``(psi_d - psi_s P) eta_d + psi_s A^-1 Gamma_s f``, so the
projection of the loads on the dynamic modes gives exactly ``Gamma_in`` and the condensed stiffness
above.  ``R_res`` and ``S_res`` (the modes not computed) stay unloaded: they are exact compliances of
the unloaded FE model, and the loads on modes that were never computed cannot be condensed.  The
gimbal damper ``D_n`` and modal damping act on the dynamic modes only (quasi-static static modes have
no rate); with structural damping ``C = beta K`` the model makes the static modes and the residual
Kelvin-Voigt first-order states instead (:mod:`masv.model`, beyond the paper), where ``beta``, ``K_tilde``
and ``D_n`` act on them exactly, and this partition gives their static (DC) values.  With ``K_tilde = 0`` the loaded condensation is exactly the paper's (the same arithmetic:
:func:`partition_modes` takes the paper's path when the static rows of ``K_tilde`` vanish).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .modal_data import ModalData
from .physics import modal_load_stiffness
from .validation import ValidationError, positive

#: The static condensations: the paper's (Eqs. 52-61) and the loaded one of SPEC 4.5.
CONDENSATIONS = ("paper", "loaded")


@dataclass(frozen=True)
class Partition:
    """Indices of the dynamic modes and the static compliances of the rest."""

    dynamic: np.ndarray      # (J,) mode indices kept as states
    static: np.ndarray       # indices collapsed into C_s and S
    C_s: np.ndarray          # (m, m) m/N
    S: np.ndarray            # (n_e, 3, m) rad/N
    cutoff_hz: float | None
    residual: bool
    condensation: str = "paper"
    #: loaded condensation (SPEC 4.5; zeros / identity-like for the paper's):
    Gamma_in: np.ndarray | None = None    # (J, m) input map of f on the dynamic modes
    Gamma_out: np.ndarray | None = None   # (J, m) output map: x_a = Gamma_out^T eta_d + C_s f
    P: np.ndarray | None = None           # (n_s, J) eta_s = A^-1 Gamma_s f - P eta_d
    S_load: np.ndarray | None = None      # (n_e, 2, 3, m) static slopes psi_tilde_s, psi_beta_s A^-1 Gamma_s
    #: the loaded static modes (rad/m per N): eta_s = Q_f f - P eta_d, Q_f = A^-1 Gamma_s (n_s, m)
    Q_f: np.ndarray | None = None
    #: the static modes under the external gimbal torques (per N m): eta_s += Q_tau tau_ext,
    #: Q_tau = A^-1 psi_beta,s^T (n_s, 3 n_e), engines in order; A = Omega_s^2 in the paper's form
    Q_tau: np.ndarray | None = None

    def static_displacement(self, f, eta_d, tau_ext=None) -> np.ndarray:
        """Quasi-static static-mode displacements ``eta_s`` (n_s,) for actuator forces ``f`` (N),
        dynamic-mode displacements ``eta_d`` and external gimbal torques ``tau_ext`` (3 per engine,
        N m, default 0): ``A^-1 (Gamma_s f + psi_beta,s^T tau_ext - K_tilde_sd eta_d)`` (SPEC 4.5),
        or ``(Gamma_s f + psi_beta,s^T tau_ext) / omega_s^2`` for the paper's condensation."""
        eta = self.Q_f @ np.asarray(f, float) - self.P @ np.asarray(eta_d, float)
        if tau_ext is not None and self.Q_tau is not None and self.Q_tau.size:
            eta = eta + self.Q_tau @ np.asarray(tau_ext, float)
        return eta


def partition_modes(modal: ModalData, cutoff_hz: float | None = None, *, residual: bool = True,
                    condensation: str = "paper") -> Partition:
    """Split ``modal`` at ``cutoff_hz`` (None: every mode dynamic) and collapse the static set.

    ``residual`` adds the exact residual flexibility ``R_res``/``S_res`` of the modes not in the
    data set (SPEC 6.4) when the data carry it.  ``condensation``: ``"paper"`` (Eqs. 52-61, the
    static modes unloaded) or ``"loaded"`` (SPEC 4.5, module docstring).
    """
    if condensation not in CONDENSATIONS:
        raise ValidationError("condensation", f"expected one of {list(CONDENSATIONS)}, got {condensation!r}")
    if cutoff_hz is not None:
        cutoff_hz = positive("cutoff_hz", cutoff_hz)
    omega = modal.omega
    rigid = np.arange(modal.n_modes) < modal.n_rigid
    if cutoff_hz is None:
        is_dyn = np.ones(modal.n_modes, bool)
    else:
        is_dyn = rigid | (omega <= 2 * np.pi * cutoff_hz)
    dyn = np.flatnonzero(is_dyn)
    sta = np.flatnonzero(~is_dyn)
    m = modal.n_actuators
    G_d, G_s = modal.gamma[dyn], modal.gamma[sta]
    P = np.zeros((sta.size, dyn.size))
    G_in = G_out = G_d
    loaded = False
    if condensation == "loaded" and sta.size and modal.n_engines:
        Kt = modal_load_stiffness(modal.engines, modal.gravity, slice(None))      # (K, K) every computed mode
        loaded = bool(np.any(Kt[sta]) or np.any(Kt[:, sta]))
    # tau_ext loads the static modes like an actuator force, in every form (SPEC 4.5)
    Psi_bs = (np.hstack([e.psi_beta[:, sta].T for e in modal.engines]) if modal.n_engines
              else np.zeros((sta.size, 0)))
    if loaded:
        K_ss, K_sd, K_ds = Kt[np.ix_(sta, sta)], Kt[np.ix_(sta, dyn)], Kt[np.ix_(dyn, sta)]
        A = np.diag(omega[sta] ** 2) + K_ss
        g = np.linalg.solve(A, G_s)                       # A^-1 Gamma_s (n_s, m)
        P = np.linalg.solve(A, K_sd)                      # A^-1 K_sd (n_s, J)
        Q_tau = np.linalg.solve(A, Psi_bs)                # A^-1 psi_beta,s^T (n_s, 3 n_e)
        G_in = G_d - K_ds @ g
        G_out = G_d - P.T @ G_s
    else:                                                 # the paper's (and K_tilde = 0): Eqs. 52, 61
        g = G_s / omega[sta, None] ** 2                   # (n_s, m)
        Q_tau = Psi_bs / omega[sta, None] ** 2
    C_s = G_s.T @ g
    S = np.zeros((modal.n_engines, 3, m))
    S_load = np.zeros((modal.n_engines, 2, 3, m))
    for i, e in enumerate(modal.engines):
        S[i] = e.psi_tilde[:, sta] @ g
        if loaded:
            S_load[i, 0] = S[i]
            S_load[i, 1] = e.psi_beta[:, sta] @ g
    if residual and modal.R_res is not None:
        C_s = C_s + modal.R_res
    if residual and modal.S_res is not None:
        S = S + modal.S_res
    if not loaded:
        C_s = 0.5 * (C_s + C_s.T)     # symmetric in exact arithmetic; the loaded C_s is not (follower thrust)
    return Partition(dyn, sta, C_s, S, cutoff_hz, bool(residual and modal.R_res is not None),
                     "loaded" if loaded else condensation, G_in, G_out, P, S_load if loaded else None, g, Q_tau)


def effective_stiffness(K_ac: np.ndarray, C_s: np.ndarray) -> np.ndarray:
    """``K_0 = (K_ac^-1 + C_s)^-1`` (paper Eq. 58, matrix form); ``K_ac`` is the (m,) diagonal."""
    K_ac = np.asarray(K_ac, float)
    if np.any(K_ac <= 0):
        raise ValidationError("K_ac", "actuator stiffnesses must be positive")
    K_0 = np.linalg.inv(np.diag(1.0 / K_ac) + C_s)
    if np.array_equal(C_s, C_s.T):
        K_0 = 0.5 * (K_0 + K_0.T)     # the paper's C_s is symmetric; the loaded one (SPEC 4.5) is not
    return K_0


def load_stiffness(modal: ModalData, cutoff_hz: float | None, *, residual: bool = True) -> np.ndarray:
    """``K_s = 1/C_s,jj`` per actuator (paper Eq. 52), N/m; inf where the static set is empty."""
    C = np.diag(partition_modes(modal, cutoff_hz, residual=residual).C_s)
    with np.errstate(divide="ignore"):
        return np.where(C > 0, 1.0 / np.where(C > 0, C, 1.0), np.inf)


@dataclass(frozen=True)
class LoadStiffnessConvergence:
    """``K_s`` per actuator against cutoff frequency (paper Figure 6)."""

    cutoff_hz: np.ndarray          # (n_c,)
    K_s: np.ndarray                # (n_c, m) truncated sum only, N/m
    K_s_residual: np.ndarray | None  # (n_c, m) with the exact residual, N/m
    K_s_exact: np.ndarray | None   # (m,) the limit: every elastic mode static (rigid-only dynamic)
    actuator_names: tuple
    K_s_cumulative: np.ndarray | None = None  # (n_c, m) from the elastic modes up to f_c only, N/m


def load_stiffness_convergence(modal: ModalData, cutoffs_hz=None) -> LoadStiffnessConvergence:
    """K_s(f_c) for a range of cutoffs: the static set shrinks as f_c grows.

    Eq. 52 sums the static modes *above* the cutoff; here the "truncated" curve sums only the modes
    of the data set between the cutoff and the highest computed mode, and the "residual" curve adds
    the exact residual of every mode not computed, so it is exact at each cutoff.  ``K_s_exact``
    (rigid modes dynamic, everything else static, with residual) estimates the simplex load spring
    ``K_L``.

    ``K_s_cumulative`` is the other reading of the paper's Figure 6 ("K_s as a function of modal
    frequency"): the load stiffness from the elastic modes up to ``f_c`` only,
    ``1 / sum_{elastic, f_k <= f_c} gamma_kj^2 / omega_k^2``: it falls monotonically towards
    ``K_s_exact`` as modes are added and shows how many modes a purely modal estimate needs.
    """
    f = modal.frequencies_hz
    if cutoffs_hz is None:
        elastic = f[modal.n_rigid:]
        lo = max(elastic[0] * 0.5, 1e-3) if elastic.size else 1.0
        hi = elastic[-1] if elastic.size else 10.0
        cutoffs_hz = np.geomspace(lo, hi, 60)
    cutoffs_hz = np.asarray(cutoffs_hz, float)
    Ks = np.array([load_stiffness(modal, fc, residual=False) for fc in cutoffs_hz])
    has_res = modal.R_res is not None
    Ksr = np.array([load_stiffness(modal, fc, residual=True) for fc in cutoffs_hz]) if has_res else None
    exact = load_stiffness(modal, 1e-9, residual=True) if has_res else None
    nr = modal.n_rigid
    contrib = modal.gamma[nr:] ** 2 / (modal.omega[nr:] ** 2)[:, None]     # (K - n_rigid, m)
    cum = np.array([contrib[f[nr:] <= fc].sum(axis=0) for fc in cutoffs_hz]).reshape(cutoffs_hz.size, -1)
    with np.errstate(divide="ignore"):
        Kcum = np.where(cum > 0, 1.0 / np.where(cum > 0, cum, 1.0), np.inf)
    return LoadStiffnessConvergence(cutoffs_hz, Ks, Ksr, exact, modal.actuator_names, Kcum)
