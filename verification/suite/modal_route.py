"""V13 (the modal route): modes given beside the imported matrices against the project's
modes of the same matrices, and MASV built from them.

When a case's imported structure is an interface TOML naming ``model.modes`` (Nastran SOL 103
modes of the structure with the rigid engines on their gimbals, :mod:`fem_models.io.modal`), the
modes go straight into MASV's modal data (:func:`fem_models.io.modal.imported_modal_data`, exact
residual from the same matrices) and are compared with the project's shift-invert Lanczos modes of
the case's FE system:

* elastic frequencies, paired by the largest mass-weighted MAC
  ``(v^T M w)^2 / ((v^T M v)(w^T M w))``: largest relative difference;
* the least MAC of a pair (one-to-one pairing required);
* the stroke participation gamma (SPEC 4.1), signs aligned by the pairing;
* MASV from the imported modes against the case's MASV: pendulum and load-resonance frequencies.

Tolerances ``tolerances.V13_*`` (what Nastran's written precision allows).  Not applicable (a
finding, with why) when the imported structure gives no modes, or is a ``.npz`` (the modes are read
beside the matrices through the interface).
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from .. import tolerances as tol
from ..checks import CaseResult, bound_check


def applies(f) -> str:
    """"" when V13 runs on these formulations, else why not (for the finding)."""
    s = f.hardware.structure
    if not s.imported:
        return "the structure is generated, not imported"
    if Path(s.file).suffix != ".toml":
        return (f"the imported structure is a {Path(s.file).suffix} file: modes given beside the matrices are read "
                "through the interface description (name the interface .toml as the structure file)")
    from fem_models.io.interface import load_interface
    if "modes" not in load_interface(s.file).model:
        return "the interface gives no modes beside the matrices (model.modes): the project's modes are used"
    return ""


def mac_pairs(Va: np.ndarray, Vb: np.ndarray, M) -> tuple:
    """For each column of ``Va`` the column of ``Vb`` with the largest mass-weighted MAC: ``(j, mac, sign)``."""
    G = Va.T @ (M @ Vb)
    na = np.einsum("ij,ij->j", Va, M @ Va)
    nb = np.einsum("ij,ij->j", Vb, M @ Vb)
    mac = G ** 2 / np.outer(na, nb)
    j = np.argmax(mac, axis=1)
    rows = np.arange(Va.shape[1])
    return j, mac[rows, j], np.sign(G[rows, j])


def v13(f, res: CaseResult) -> None:
    from fem_models.io.modal import imported_modal_data
    from fem_models.modes import solve_modes

    from ..formulations import build_masv_model, damped
    from ..runner import fem_frequencies

    why = applies(f)
    if why:
        if f.hardware.structure.imported:
            res.add_finding(f"V13 not applicable: {why}", "info", "V13")
        return
    system = f.system
    md, w2, V, info = imported_modal_data(system, f.hardware.structure.file, zeta=0.0, residual=True)
    _, md = damped(md, f.hardware, f.settings)          # the case's structural damping, as f.modal
    n_r = md.n_rigid
    # the project's modes of the same matrices: as many as the case computes (a Nastran file may
    # hold thousands); each is paired with the best of ALL imported modes, so a mode at the edge
    # of the set still finds its partner
    k = min(w2.size, f.modal.omega.size)
    w2p, Vp = solve_modes(system, k)
    ea, eb = slice(n_r, k), slice(n_r, w2.size)
    j, mac, sgn = mac_pairs(Vp[:, ea], V[:, eb], system.M)
    one_to_one = np.unique(j).size == j.size
    fp = np.sqrt(w2p[ea]) / (2 * np.pi)
    fi = np.sqrt(w2[eb][j]) / (2 * np.pi)
    ferr = np.abs(fi - fp) / fp
    src_i = f"imported modes ({Path(md.provenance['solver'].split(': ', 1)[1].split(' ')[0]).name})"
    src_p = "project's modes (eigsh)"
    res.checks.append(bound_check("V13", f"elastic frequencies, {k - n_r} modes paired by MAC (worst at "
                                  f"{fp[np.argmax(ferr)]:.4g} Hz)", "1", float(ferr.max()), "relative", tol.V13_FREQ_REL,
                                  src_p, src_i, reference=float(fp[np.argmax(ferr)]), value=float(fi[np.argmax(ferr)]),
                                  note=f"constraint residual {info['constraint_residual']:.1e}, |Phi^T M Phi - I| "
                                       f"{info['orthonormality']:.1e}"))
    res.checks.append(bound_check("V13", "least MAC of paired modes (1 - MAC)" + ("" if one_to_one else
                                  ": pairing NOT one-to-one"), "1", float(1 - mac.min()) if one_to_one else 1.0,
                                  "1 - MAC", 1 - tol.V13_MAC_MIN, src_p, src_i, note="mass-weighted MAC"))
    # gamma of the paired modes, signs aligned by the pairing
    gp = Vp[:, ea].T @ system.B
    gi = md.gamma[n_r:][j] * sgn[:, None]
    gerr = float(np.abs(gi - gp).max() / np.abs(gp).max())
    res.checks.append(bound_check("V13", "stroke participation gamma of the paired modes", "1", gerr,
                                  "max difference / max |gamma|", tol.V13_GAMMA_REL, src_p, src_i))
    masv_i = build_masv_model(md, f.hardware, f.settings)
    a, b = fem_frequencies(f.masv), fem_frequencies(masv_i)
    for q in ("pendulum_hz", "load_resonance_hz"):
        r, v = np.asarray(a[q]), np.asarray(b[q])
        e = np.abs(v - r) / r
        m = int(np.argmax(e))
        res.checks.append(bound_check("V13", f"MASV {q.replace('_hz', '').replace('_', '-')} frequencies from the "
                                      "imported modes", "1", float(e.max()), "relative", tol.V13_MASV_REL,
                                      "MASV (project's modes)", "MASV (imported modes)", reference=float(r[m]),
                                      value=float(v[m])))
