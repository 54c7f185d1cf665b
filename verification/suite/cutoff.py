"""V10: convergence of MASV with the cutoff ``f_c``, with and without the exact residual.

The pendulum frequencies (actuators as springs) of MASV at each cutoff of ``cutoffs_hz`` against
the full FE model: with the exact residual the error must not grow with the cutoff, and the
residual must be more accurate than truncation by ``V10_RESIDUAL_GAIN`` at every cutoff.  When that fails, the finding
gives the error floor with every computed mode dynamic (is the quasi-static treatment the cause?).
Also the paper's Figure 6 (``K_s`` against the cutoff).

The FEM mode count (:func:`v10_mode_count`): MASV built from the lowest ``n`` FE eigenmodes for
a rising ``n`` (each with its own exact residual and gimbal residual vectors, SPEC 4.6), its
pendulum and load-resonance frequencies against the full FEM: with every computed mode dynamic
the error must not grow with ``n``; at the case's cutoff it must be within V6's tolerance at the
case's count, and the report states the smallest count that is.  The same study without the gimbal residual vectors (the paper's form,
the gimbal loads on the computed modes only) is reported beside it, with its error.
"""
from __future__ import annotations

import numpy as np

from masv.analysis import load_resonance_frequencies_hz, pendulum_modes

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


def mode_counts(n_rigid: int, n_total: int) -> list[int]:
    """The FEM mode counts of the study: the rigid modes plus 1/8, 1/4, 1/2 and all of the computed
    elastic eigenmodes (at least one each, no repeats)."""
    n_el = n_total - n_rigid
    return sorted({n_rigid + max(1, (n_el * k) // 8) for k in (1, 2, 4, 8)})


def _mode_count_errors(f, f_pend, f_load, counts, gimbal_residual: bool) -> tuple[np.ndarray, np.ndarray]:
    """Largest relative pendulum / load-resonance error against the full FEM for each mode count:
    ``(at the case's cutoff, with every computed mode dynamic)``."""
    from fem_models.modes import mode_count_study

    from ..formulations import build_masv_model, damped

    def error(mdl, md) -> float:
        e_p = np.max(np.abs(pendulum_modes(mdl, md.n_gimbal_modes).frequencies_hz / f_pend - 1))
        return float(max(e_p, np.max(np.abs(load_resonance_frequencies_hz(mdl) / f_load - 1))))

    w2, V = f.eigen
    at_cutoff, dynamic = [], []
    for md in mode_count_study(f.system, w2, V, counts, gimbal_residual=gimbal_residual):
        _, md = damped(md, f.hardware, f.settings)
        at_cutoff.append(error(build_masv_model(md, f.hardware, f.settings), md))
        dynamic.append(error(build_masv_model(md, f.hardware, f.settings, cutoff_hz=None), md))
    return np.array(at_cutoff), np.array(dynamic)


def _needed(n_el, err) -> str:
    ok = [n for n, e in zip(n_el, err) if e <= tol.V6_REL_MASV]
    return f"{ok[0]} elastic modes" if ok else f"more than {n_el[-1]} elastic modes"


def v10_mode_count(f, f_pend, f_load, res: CaseResult) -> None:
    """MASV's pendulum and load-resonance frequencies against the full FEM as the FEM mode count
    grows (module docstring).  ``f_pend``, ``f_load``: the full FEM's (Hz).

    Monotone convergence is judged with every computed mode dynamic: the modes and the residual
    vectors of ``n`` modes span a subspace of those of ``n + 1`` (the vectors are the gimbal ports'
    static shapes, the same for every ``n``), so the Rayleigh-Ritz frequencies can only fall towards
    the full FEM's.  At the case's cutoff the error tends to the floor of the quasi-static treatment
    above ``f_c`` instead, which need not be approached monotonically; there it is bounded at the
    case's count, and the count each form needs is stated."""
    if f.eigen is None or f.system is None:
        return
    st = f.settings
    counts = mode_counts(f.modal.n_rigid, f.eigen[0].size)
    n_el = [n - f.modal.n_rigid for n in counts]
    err, err_dyn = _mode_count_errors(f, f_pend, f_load, counts, True)          # with the vectors
    paper, _ = _mode_count_errors(f, f_pend, f_load, counts, False)             # the paper's form
    case_err = err[-1] if st.gimbal_residual else paper[-1]
    mono = all(b <= a * (1 + tol.V10_MODES_SLACK) + tol.V10_MODES_FLOOR for a, b in zip(err_dyn, err_dyn[1:]))
    table = ", ".join(f"{n}: {e:.2e} / {p:.2e}" for n, e, p in zip(n_el, err, paper))
    table_dyn = ", ".join(f"{n}: {e:.2e}" for n, e in zip(n_el, err_dyn))
    need, need_p = _needed(n_el, err), _needed(n_el, paper)
    res.checks.append(flag_check("V10", "pendulum and load-resonance error (vs full FEM) does not grow with the FEM "
                                        "mode count (every computed mode dynamic, gimbal residual vectors)", mono,
                                 "full FEM", "MASV", note=f"elastic modes: error {table_dyn}"))
    res.checks.append(bound_check("V10", f"pendulum and load-resonance frequencies with the case's {n_el[-1]} FEM modes "
                                         f"at f_c {st.cutoff_hz:g} Hz", "1", case_err, "relative", tol.V6_REL_MASV,
                                  "full FEM", "MASV" + ("" if st.gimbal_residual else " (paper's form: no gimbal residual vectors)"),
                                  note=f"elastic modes: error with the gimbal residual vectors / without (the paper's "
                                       f"form) {table}; needed for {tol.V6_REL_MASV:g}: {need} with the vectors, "
                                       f"{need_p} without"))
    res.add_finding(f"V10: FEM modes needed for MASV's pendulum and load-resonance frequencies within "
                    f"{100 * tol.V6_REL_MASV:g} % of the full FEM at f_c {st.cutoff_hz:g} Hz: {need} with the gimbal "
                    f"residual vectors (SPEC 4.6); the paper's form (gimbal loads on the computed modes only) needs "
                    f"{need_p}, and is {paper[-1]:.2e} off with {n_el[-1]} (with the vectors {err[-1]:.2e})", "info", "V10")
    res.tables["mode_count_convergence"] = {
        "columns": ["elastic FEM modes", "max error at f_c, gimbal residual vectors", "max error at f_c, paper's form",
                    "max error, every mode dynamic (vectors)"],
        "rows": [[n, e, p, d] for n, e, p, d in zip(n_el, err, paper, err_dyn)]}
    res.add_figure("mode_count_convergence", figures.mode_count_convergence(n_el, err, paper, st.cutoff_hz,
                                                                            tol_rel=tol.V6_REL_MASV), "V10")


def ks_figure(f, res: CaseResult) -> None:
    """The paper's Figure 6: K_s against the cutoff (SPEC 4.3), the report's one drawing of it."""
    from ..paper_figures import fig6_load_stiffness

    res.add_figure("ks_convergence", fig6_load_stiffness(f), "V10")
