"""V10: convergence of MASV with the cutoff ``f_c``, with and without the exact residual.

The pendulum frequencies (actuators as springs) of MASV at each cutoff of ``cutoffs_hz`` against
the full FE model: with the exact residual the error must not grow with the cutoff, and the
residual must be more accurate than truncation by ``V10_RESIDUAL_GAIN`` at every cutoff.  When that fails, the finding
gives the error floor with every computed mode dynamic (is the quasi-static treatment the cause?).
Also the paper's Figure 6 (``K_s`` against the cutoff).
"""
from __future__ import annotations

import numpy as np

from masv.analysis import pendulum_modes

from .. import figures
from .. import tolerances as tol
from ..checks import CaseResult, bound_check, flag_check

#: A floor below this fraction of the smallest residual error means the quasi-static treatment of
#: the computed modes above f_c is the cause of a non-monotone convergence.
FLOOR_FRACTION = 0.1


def v10(f, f_ref, res: CaseResult) -> None:
    """``f_ref``: full-FEM spring-mode frequencies (Hz) of the gimbal modes (V6's reference)."""
    from ..formulations import build_masv_model

    modal, st = f.modal, f.settings
    err_r, err_t = [], []
    for fc in st.cutoffs_hz:
        for resid, store in ((True, err_r), (False, err_t)):
            mdl = build_masv_model(modal, f.hardware, st, cutoff_hz=fc, residual=resid)
            fp = pendulum_modes(mdl, modal.n_gimbal_modes).frequencies_hz
            store.append(float(np.max(np.abs(fp / f_ref - 1))))
    mono = all(b <= a * (1 + tol.V10_MONOTONE_SLACK) + 1e-15 for a, b in zip(err_r, err_r[1:]))
    better = all(tol.V10_RESIDUAL_GAIN * r < t for r, t in zip(err_r, err_t))
    table = ", ".join(f"{fc:g} Hz: {r:.2e} / {t:.2e}" for fc, r, t in zip(st.cutoffs_hz, err_r, err_t))
    res.checks.append(flag_check("V10", "pendulum-frequency error (vs full FEM) does not grow with the cutoff (exact residual)",
                                 mono, "full FEM", "MASV with residual", note=table))
    res.checks.append(flag_check("V10", f"the exact residual is more accurate than truncation by a factor "
                                        f"{tol.V10_RESIDUAL_GAIN:g} at every cutoff",
                                 better, "MASV without residual", "MASV with residual",
                                 note=table + "; smallest ratio truncation/residual "
                                      f"{min(t / r if r > 0 else np.inf for r, t in zip(err_r, err_t)):.3g}"))
    res.checks.append(bound_check("V10", f"pendulum frequencies at the largest cutoff {st.cutoffs_hz[-1]:g} Hz (with residual)",
                                  "1", err_r[-1], "relative", tol.V6_REL_MASV, "full FEM", "MASV with residual"))
    if not (mono and better):
        full = build_masv_model(modal, f.hardware, st, cutoff_hz=None, residual=True)
        fp = pendulum_modes(full, modal.n_gimbal_modes).frequencies_hz
        floor = float(np.max(np.abs(fp / f_ref - 1)))
        cause = ("the quasi-static treatment of the computed modes above the cutoff is the cause (their inertia and, "
                 "under load, their gravity and thrust terms are neglected: paper Section 4, SPEC 4.2)"
                 if floor < FLOOR_FRACTION * min(err_r) else
                 "the error stays even then: the residual flexibility or the reference is the cause")
        res.add_finding(f"V10: the pendulum error with the exact residual does not fall monotonically ({table}); "
                        f"with every computed mode dynamic (only the residual static) it is {floor:.2e}: {cause}",
                        "info", "V10")
    res.tables["cutoff_convergence"] = {"columns": ["cutoff Hz", "max pendulum error, with residual", "without residual"],
                                        "rows": [[fc, r, t] for fc, r, t in zip(st.cutoffs_hz, err_r, err_t)]}
    res.add_figure("cutoff_convergence", figures.cutoff_convergence(st.cutoffs_hz, err_r, err_t, tol_rel=tol.V6_REL_MASV,
                                                                       gain=tol.V10_RESIDUAL_GAIN), "V10")


def ks_figure(f, res: CaseResult) -> None:
    """The paper's Figure 6: K_s against the cutoff (SPEC 4.3), the report's one drawing of it."""
    from ..paper_figures import fig6_load_stiffness

    res.add_figure("ks_convergence", fig6_load_stiffness(f), "V10")
