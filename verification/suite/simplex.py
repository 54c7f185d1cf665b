"""V1 and V2: the simplex model (paper Eqs. 15-23) against its MASV form and the closed forms.

V1: MASV built from one rigid mode with ``gamma = R/sqrt(J_n)`` and the static residual ``1/K_L``
is the simplex model (SPEC 4.2: the simplex model is the all-static case), so eigenvalues and
responses agree to rounding.  V2: the pendulum and load-resonance frequencies against Eqs. 9-10,
and the piston antiresonance of ``x_a/i_c`` against ``omega_L``.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import control
import numpy as np

from masv import plots
from masv import signals as sig
from masv.analysis import (load_resonance_modes, loop_break_margins, loop_break_response, pendulum_modes,
                           piston_antiresonance_hz, transmission_zeros)
from masv.frequency import dense_frequency_response, frequency_response
from masv.model import build_masv
from masv.simplex import load_resonance_frequency_hz, pendulum_frequency_hz, simplex_modal_data, simplex_model

from .. import tolerances as tol
from ..checks import CaseResult, bound_check, relative_check
from ..compare import match_eigenvalues

#: V1 response band (Hz) and points: two decades either side of the 6-12 Hz load resonances.
V1_BAND_HZ = (0.1, 100.0)
V1_N_FREQ = 400
#: V2 antiresonance search band, as fractions of the closed-form f_L.
V2_NOTCH_BAND = (0.2, 4.0)
#: Loop-break Nichols grid (Hz, points) and the step shown (A, s).
NICHOLS_GRID = (0.05, 300.0, 1500)
STEP_AMPLITUDE_A = 1e-4
STEP_DURATION_S = 1.0


@dataclass(frozen=True)
class SimplexFormulations:
    """The two forms of the simplex actuator: the paper's matrices and MASV's modal form."""

    actuator: object
    load: object
    simplex: object          # control.StateSpace, Eqs. 21-23
    masv: object             # MasvModel from simplex_modal_data


def build_simplex(actuator, load) -> SimplexFormulations:
    return SimplexFormulations(actuator, load, simplex_model(actuator, load),
                               build_masv(simplex_modal_data(load), actuator))


def simplex_frequencies(actuator, load) -> dict:
    """The baseline quantities of a simplex case (V11)."""
    return {"pendulum_hz": [pendulum_frequency_hz(actuator, load)],
            "load_resonance_hz": [load_resonance_frequency_hz(load)]}


def v1(s: SimplexFormulations, res: CaseResult):
    """Eigenvalues and responses of the simplex matrices against MASV (to rounding)."""
    sx, model = s.simplex, s.masv
    f = np.geomspace(*V1_BAND_HZ, V1_N_FREQ)
    e1 = np.sort_complex(np.linalg.eigvals(sx.A))
    e2 = np.sort_complex(np.linalg.eigvals(model.ss.A))
    a, b = match_eigenvalues(e1, e2)
    err = float(np.max(np.abs(a - b)) / np.max(np.abs(a)))
    res.checks.append(bound_check("V1", "closed-loop eigenvalues (all 6), max |d lambda| / max |lambda|", "1", err,
                                  "relative", tol.V1_REL, "simplex Eqs. 15-23", "MASV (rigid mode + R_res = 1/K_L)"))
    outs = [sig.beta("E1", "pitch"), sig.actuator_signal("x_a", "A1")]
    Hs = dense_frequency_response(sx.A, sx.B, sx.C, sx.D, f)
    Hm = frequency_response(model, f, [sig.command("A1")], outs)
    for k, name in enumerate(("beta/i_c", "x_a/i_c")):
        e = float(np.max(np.abs(Hm[:, k, 0] - Hs[:, k, 0]) / np.abs(Hs[:, k, 0])))
        res.checks.append(bound_check("V1", f"frequency response {name}, 0.1-100 Hz, max relative difference", "1", e,
                                      "relative", tol.V1_REL, "simplex Eqs. 15-23", "MASV structured response",
                                      signals=(outs[k], sig.command("A1"))))
    for name, k, unit in (("bode_x_a", 1, "m/A"), ("bode_beta", 0, "rad/A")):
        q = ("x_a", "beta")[1 - k]
        res.add_figure(name, plots.bode(f, {"simplex": Hs[:, k, 0], "MASV": Hm[:, k, 0]}, f"{q} / i_c", unit,
                                        caption=f"V1: {q}/i_c of the simplex model, its state space (Eqs. 15-23, "
                                                f"solid) and MASV's structured response (dashed); V1 bounds their "
                                                f"largest relative difference by {tol.V1_REL:g}"), "V1")


def v2(s: SimplexFormulations, res: CaseResult):
    """Pendulum / load resonance against Eqs. 9-10, the x_a/i_c zero and the piston notch."""
    act, load, sx, model = s.actuator, s.load, s.simplex, s.masv
    fp_cf, fl_cf = pendulum_frequency_hz(act, load), load_resonance_frequency_hz(load)
    # pendulum mode of the simplex matrices with x_i frozen: the (beta, beta') block of Eq. 21
    fp_ss = math.sqrt(-sx.A[5, 4]) / (2 * math.pi)
    res.checks.append(relative_check("V2", "pendulum frequency f_p", "Hz", fp_cf, "closed form Eq. 9", fp_ss,
                                     "simplex Eq. 21 (x_i frozen)", tol.V2_CLOSED_FORM_REL))
    res.checks.append(relative_check("V2", "pendulum frequency f_p", "Hz", fp_cf, "closed form Eq. 9",
                                     pendulum_modes(model, 1).frequencies_hz[0], "MASV pendulum mode",
                                     tol.V2_CLOSED_FORM_REL))
    z = transmission_zeros(sx.A, sx.B[:, 0], sx.C[1], sx.D[1, 0])
    z = z[np.abs(z.imag) > 0]
    fz = float(np.abs(z[np.argmin(np.abs(np.abs(z) - 2 * math.pi * fl_cf))]) / (2 * math.pi)) if z.size else math.nan
    io = (sig.actuator_signal("x_a", "A1"), sig.command("A1"))
    res.checks.append(relative_check("V2", "x_a/i_c transmission zero", "Hz", fl_cf, "closed form Eq. 10", fz,
                                     "simplex x_a/i_c zeros", tol.V2_CLOSED_FORM_REL, signals=io))
    res.checks.append(relative_check("V2", "load resonance f_L", "Hz", fl_cf, "closed form Eq. 10",
                                     load_resonance_modes(model, 1).frequencies_hz[0], "MASV load-resonance mode",
                                     tol.V2_CLOSED_FORM_REL))
    f_ar = piston_antiresonance_hz(model, 0, band_hz=(V2_NOTCH_BAND[0] * fl_cf, V2_NOTCH_BAND[1] * fl_cf))
    res.checks.append(relative_check("V2", "piston antiresonance |x_a/i_c| notch", "Hz", fl_cf, "closed form Eq. 10",
                                     f_ar, "MASV frequency response", tol.V2_ANTIRESONANCE_REL, signals=io))


def loop_break_and_step(s: SimplexFormulations, res: CaseResult) -> list:
    """The servo loop break (Nichols, margins table) and the step response of the simplex model.

    Returns the margins rows (``[actuator, GM dB, at Hz, PM deg, at Hz]``)."""
    sx, model = s.simplex, s.masv
    fl = np.geomspace(*NICHOLS_GRID)
    mg = loop_break_margins(model, 0)
    res.add_figure("nichols", plots.nichols({"MASV loop break A1": loop_break_response(model, 0, fl)},
                                            "servo loop break", {"MASV loop break A1": mg}, fl,
                                            caption="V2: Nichols chart of the simplex servo loop opened at the valve "
                                                    "torque summing junction (MASV), dots at 1-2-5 Hz; square: gain "
                                                    "margin at the phase crossover, diamond: phase margin at the gain "
                                                    "crossover (the margins table); red cross: the critical point -1"),
                   "V2")
    t = np.linspace(0, STEP_DURATION_S, 1001)
    r = control.forced_response(sx, T=t, U=STEP_AMPLITUDE_A * np.ones_like(t))
    res.add_figure("step", plots.step({"simplex x_a": (t, r.outputs[1])}, f"step {STEP_AMPLITUDE_A:g} A", "x_a, m",
                                      caption=f"the simplex model's piston stroke x_a after a {STEP_AMPLITUDE_A:g} A "
                                              f"step of the command (python-control forced response)"), "V1")
    rows = [["A1", mg.gain_margin_db, mg.phase_crossover_hz, mg.phase_margin_deg, mg.gain_crossover_hz]]
    res.tables["margins"] = {"columns": ["actuator", "gain margin dB", "at Hz", "phase margin deg", "at Hz"],
                             "rows": rows}
    return rows
