"""Load-stiffness convergence with the modal cutoff on FEM modal data (paper Figure 6, Eq. 52;
SPEC 4.3, V10).

``K_s,j(f_c) = 1 / C_s,jj(f_c)`` with the static compliance of the modes above the cutoff ``f_c``
(all rigid modes and the elastic modes with ``f_k <= f_c`` dynamic).  The sums are those of
:func:`masv.partition.load_stiffness_convergence` (one implementation for both packages); this
module adds the FEM side's defaults: a cutoff below the first elastic mode (every elastic mode
static) and one just above each computed mode, and it requires the exact residual flexibility, so
that the limit is exact:

* ``K_s`` (truncated): only the computed modes above ``f_c`` are static (what a truncated modal
  sum gives; too stiff: the missing modes are missing);
* ``K_s_residual``: ``R_res`` of every mode not computed is added, so it is exact at every cutoff;
* ``K_s_exact``: the limit ``f_c -> 0``, the exact load stiffness ``1 / C_full,jj``;
* ``K_s_cumulative``: the elastic modes up to ``f_c`` only (converges to ``K_s_exact`` from above).
"""
from __future__ import annotations

import numpy as np

from masv.modal_data import ModalData
from masv.partition import LoadStiffnessConvergence, load_stiffness_convergence
from masv.validation import ValidationError


def ks_convergence(modal: ModalData, f_c_hz=None) -> LoadStiffnessConvergence:
    """``K_s(f_c)`` per actuator for cutoffs ``f_c_hz`` (Hz, positive; default: half the first elastic
    frequency, then just above each computed elastic mode but the last)."""
    if modal.R_res is None:
        raise ValidationError("R_res", "ks_convergence needs the exact residual flexibility (compute_modal_data(residual=True))")
    if f_c_hz is None:
        f = modal.frequencies_hz[modal.n_rigid:]
        f_c_hz = np.concatenate([[0.5 * f[0]], f[:-1] * (1 + 1e-9)])
    return load_stiffness_convergence(modal, np.asarray(f_c_hz, float))


def plot_ks_convergence(conv: LoadStiffnessConvergence, title: str = ""):
    """Figure 6 (:func:`masv.plots.ks_convergence`); returns the matplotlib Figure."""
    from masv.plots import ks_convergence as plot
    return plot(conv, title)
