"""Findings on the closed-loop stability of MASV (and of the Exudyn linearisation beside it).

An unstable or barely damped closed-loop mode is never silently passed: it is a finding of
severity "critical" (unstable) or "warning" (barely damped), shown next to the verdict.
"""
from __future__ import annotations

import math

import numpy as np

from masv.analysis import unstable_eigenvalues
from masv.model import build_masv

from ..checks import CaseResult
from ..tolerances import REQUIRED_GAIN_MARGIN_DB, REQUIRED_PHASE_MARGIN_DEG
from ..compare import damping_ratio, upper_eigenvalues

#: Load modes with less damping than this are reported as findings.
MIN_LOAD_MODE_DAMPING = 0.05
#: The paper's default modal damping ratio (SPEC 4.1), used to say whether an instability of the
#: undamped cross-verification model survives realistic structural damping.
PAPER_MODAL_DAMPING = 0.005
#: Closed-loop modes checked for low damping: between these frequencies (Hz).  Below 2 Hz sit the
#: hydraulic washout and position-loop poles (real or heavily damped); 30 Hz bounds the band where
#: the pendulum and load modes of an RS-25-class engine lie (SPEC 5: f_L 6-12 Hz).
LOW_DAMPING_BAND_HZ = (2.0, 30.0)


def stability_findings(model, res: CaseResult, ss_ex=None) -> None:
    """Unstable or barely damped closed-loop modes of ``model`` (a ``MasvModel``) as findings.

    A case may run with undamped elastic modes (``analysis.damping.zeta = 0``, SPEC 4.4); when
    that makes MASV unstable, the same model is rebuilt with the paper's 0.5 % modal damping and
    the finding says whether the instability survives it, and whether the Exudyn linearisation
    ``ss_ex`` shows it too."""
    un = sorted(unstable_eigenvalues(model), key=lambda z: -z.real)
    if un:
        z = un[0]
        msg = (f"UNSTABLE: MASV has {len(un)} eigenvalue(s) with positive real part, e.g. "
               f"{z.real:.4g}{z.imag:+.4g}j rad/s ({abs(z) / 2 / math.pi:.2f} Hz, zeta {damping_ratio(z):.2e})")
        if ss_ex is not None:
            ev = np.linalg.eigvals(ss_ex.A)
            ze = ev[np.argmax(ev.real)]
            msg += (f"; the Exudyn linearisation's least stable eigenvalue is {ze.real:.4g}{ze.imag:+.4g}j rad/s "
                    f"({abs(ze) / 2 / math.pi:.2f} Hz, zeta {damping_ratio(ze):.2e})")
        md = model.modal
        if np.all(md.zeta[md.n_rigid:] == 0) and md.n_modes > md.n_rigid:
            damped = build_masv(md, list(model.actuators), cutoff_hz=model.cutoff_hz,
                                residual=model.partition.residual, zeta=PAPER_MODAL_DAMPING,
                                condensation=model.condensation)
            n_d = len(unstable_eigenvalues(damped))
            msg += (f"; with the paper's {100 * PAPER_MODAL_DAMPING:g} % modal damping MASV has {n_d}: "
                    + ("an undamped elastic mode coupled to the servo loop (a finding of the zeta = 0 "
                       "cross-verification, not of the damped design model)" if n_d == 0 else
                       "the instability is not an artefact of zero structural damping"))
        res.add_finding(msg, "critical")
    lo, hi = LOW_DAMPING_BAND_HZ
    ev = upper_eigenvalues(np.linalg.eigvals(model.ss.A), hi)
    osc = [z for z in ev if z.imag > 1e-6 and abs(z) > 2 * math.pi * lo]
    low = [z for z in osc if damping_ratio(z) < MIN_LOAD_MODE_DAMPING]
    if low:
        z = min(low, key=damping_ratio)
        res.add_finding(f"barely damped closed-loop mode(s) below {hi:g} Hz: zeta = {damping_ratio(z):.4f} at "
                        f"{abs(z) / 2 / math.pi:.2f} Hz (threshold {MIN_LOAD_MODE_DAMPING})", "warning")


def margin_findings(rows, res: CaseResult) -> None:
    """A loop break below the margin requirement (``tolerances.REQUIRED_GAIN_MARGIN_DB`` /
    ``REQUIRED_PHASE_MARGIN_DEG``) is a warning finding.  Margins are distances from -1 (never
    negative, ``masv.margins``); an unstable loop is the critical finding of
    :func:`stability_findings`, from the closed-loop eigenvalues.

    ``rows``: ``[actuator, gain margin dB, at Hz, phase margin deg, at Hz]`` as in the margins table."""
    gm_req, pm_req = REQUIRED_GAIN_MARGIN_DB, REQUIRED_PHASE_MARGIN_DEG
    for r in rows:
        low_gm = np.isfinite(r[1]) and r[1] < gm_req
        low_pm = np.isfinite(r[3]) and r[3] < pm_req
        if low_gm or low_pm:
            what = " and ".join(w for w, bad in ((f"gain margin {r[1]:.2f} dB at {r[2]:.3f} Hz (< {gm_req:g} dB)", low_gm),
                                                  (f"phase margin {r[3]:.2f} deg at {r[4]:.3f} Hz (< {pm_req:g} deg)", low_pm)) if bad)
            res.add_finding(f"LOW MARGIN: loop break {r[0]} has {what}", "warning")
