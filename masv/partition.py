"""Static/dynamic mode partition (paper Section 4, SPEC 4.2) and the load stiffness of Eq. 52.

Modes with ``omega_k <= 2 pi f_c`` and all rigid modes are *dynamic*; the rest are *static* and
enter only through their compliance:

* ``C_s = R_res + sum_{k static} gamma_k gamma_k^T / omega_k^2`` (m x m, Eq. 52 in matrix form),
* ``S_e = S_res,e + sum_{k static} psi_tilde_e,k gamma_k^T / omega_k^2`` (3 x m, Eq. 61),
* ``K_0 = (K_ac^-1 + C_s)^-1`` (Eq. 58 in matrix form).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .modal_data import ModalData
from .validation import ValidationError, positive


@dataclass(frozen=True)
class Partition:
    """Indices of the dynamic modes and the static compliances of the rest."""

    dynamic: np.ndarray      # (J,) mode indices kept as states
    static: np.ndarray       # indices collapsed into C_s and S
    C_s: np.ndarray          # (m, m) m/N
    S: np.ndarray            # (n_e, 3, m) rad/N
    cutoff_hz: float | None
    residual: bool


def partition_modes(modal: ModalData, cutoff_hz: float | None = None, *, residual: bool = True) -> Partition:
    """Split ``modal`` at ``cutoff_hz`` (None: every mode dynamic) and collapse the static set.

    ``residual`` adds the exact residual flexibility ``R_res``/``S_res`` of the modes not in the
    data set (SPEC 6.4) when the data carry it.
    """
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
    g = modal.gamma[sta] / omega[sta, None] ** 2          # (n_s, m)
    C_s = modal.gamma[sta].T @ g
    S = np.zeros((modal.n_engines, 3, m))
    for i, e in enumerate(modal.engines):
        S[i] = e.psi_tilde[:, sta] @ g
    if residual and modal.R_res is not None:
        C_s = C_s + modal.R_res
    if residual and modal.S_res is not None:
        S = S + modal.S_res
    C_s = 0.5 * (C_s + C_s.T)
    return Partition(dyn, sta, C_s, S, cutoff_hz, bool(residual and modal.R_res is not None))


def effective_stiffness(K_ac: np.ndarray, C_s: np.ndarray) -> np.ndarray:
    """``K_0 = (K_ac^-1 + C_s)^-1`` (paper Eq. 58, matrix form); ``K_ac`` is the (m,) diagonal."""
    K_ac = np.asarray(K_ac, float)
    if np.any(K_ac <= 0):
        raise ValidationError("K_ac", "actuator stiffnesses must be positive")
    K_0 = np.linalg.inv(np.diag(1.0 / K_ac) + C_s)
    return 0.5 * (K_0 + K_0.T)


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
