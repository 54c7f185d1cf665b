"""Load-stiffness convergence with the modal cutoff (paper Figure 6, Eq. 52; SPEC 4.3, V10).

``K_s,j(f_c) = 1 / C_s,jj(f_c)`` with the static compliance of the modes above the cutoff
``f_c`` (all rigid modes and the elastic modes with ``f_k <= f_c`` dynamic):

* truncated: ``C_s(f_c) = sum_{computed k, f_c < f_k} gamma_k gamma_k^T / omega_k^2`` (what a
  truncated modal sum gives; converges from above in K_s: the missing modes make it too stiff);
* exact: ``C_s(f_c) = R_res + sum_{computed k, f_c < f_k} ...`` (the exact residual of every mode
  not computed is added); its limit ``f_c -> 0`` is the exact load stiffness ``1 / C_full,jj``.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from masv.modal_data import ModalData
from masv.validation import ValidationError


@dataclass(frozen=True)
class KsConvergence:
    """K_s per actuator (N/m) against the cutoff frequency (Hz)."""

    f_c_hz: np.ndarray          # (n,)
    K_s_truncated: np.ndarray   # (n, m) from the truncated sum (no residual)
    K_s_exact: np.ndarray       # (n, m) with the exact residual
    K_s_limit: np.ndarray       # (m,) exact load stiffness (all elastic flexibility static)
    actuator_names: tuple


def ks_convergence(modal: ModalData, f_c_hz=None) -> KsConvergence:
    """``K_s(f_c)`` per actuator for cutoffs ``f_c_hz`` (default: just below each computed mode).

    The truncated curve counts only the computed modes ABOVE the cutoff as static, i.e. it is the
    load stiffness a designer gets when the modes above ``f_c`` are those up to the highest computed.
    """
    if modal.R_res is None:
        raise ValidationError("R_res", "ks_convergence needs the exact residual flexibility (compute_modal_data(residual=True))")
    nr = modal.n_rigid
    f = modal.frequencies_hz
    if f_c_hz is None:
        f_c_hz = np.concatenate([[0.0], f[nr:-1]])  # cutoff 0 (all static) and at each mode (that mode dynamic)
    f_c_hz = np.asarray(f_c_hz, float)
    m = modal.n_actuators
    g = modal.gamma[nr:]
    w2 = modal.omega[nr:] ** 2
    contrib = g**2 / w2[:, None]  # (K_e, m) diagonal terms
    trunc = np.zeros((f_c_hz.size, m))
    exact = np.zeros((f_c_hz.size, m))
    for i, fc in enumerate(f_c_hz):
        static = f[nr:] > fc
        c = contrib[static].sum(axis=0)
        trunc[i] = np.where(c > 0, 1.0 / np.where(c > 0, c, 1.0), np.inf)
        exact[i] = 1.0 / (np.diag(modal.R_res) + c)
    limit = 1.0 / (np.diag(modal.R_res) + contrib.sum(axis=0))
    return KsConvergence(f_c_hz, trunc, exact, limit, modal.actuator_names)


def plot_ks_convergence(conv: KsConvergence, actuators=None, ax=None):
    """Figure 6: K_s vs cutoff frequency, truncated (dashed) and with exact residual (solid).

    Returns the matplotlib Figure.
    """
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    if ax is None:
        fig, ax = plt.subplots(figsize=(7, 4.5))
    else:
        fig = ax.figure
    names = list(conv.actuator_names)
    sel = range(len(names)) if actuators is None else [names.index(a) for a in actuators]
    for j in sel:
        (line,) = ax.plot(conv.f_c_hz, conv.K_s_exact[:, j] / 1e6, "-", label=f"{names[j]} exact residual")
        ax.plot(conv.f_c_hz, conv.K_s_truncated[:, j] / 1e6, "--", color=line.get_color(), label=f"{names[j]} truncated sum")
        ax.axhline(conv.K_s_limit[j] / 1e6, color=line.get_color(), lw=0.5)
    ax.set_xlabel("cutoff frequency f_c (Hz)")
    ax.set_ylabel("load stiffness K_s = 1/C_s (MN/m)")
    ax.set_title("Load-stiffness convergence with modal cutoff (paper Fig. 6)")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=7)
    return fig
