"""Every tolerance of the verification matrix (SPEC Section 8), in one place.

Tolerances are never loosened to make a case pass: a failing check is a finding to explain.
"""
from __future__ import annotations

#: V1: MASV (rigid mode + static 1/K_L) vs the simplex model: identical to rounding.
V1_REL = 1e-9
#: V2: closed forms of Eqs. 9-10 against the model's eigen-solution (exact to rounding) ...
V2_CLOSED_FORM_REL = 1e-9
#: ... and the piston antiresonance against omega_L ("few %").
V2_ANTIRESONANCE_REL = 0.03
#: V3: FEM against beam theory (first bending, Euler-Bernoulli) at the default mesh ...
V3_BEAM_REL = 0.02
#: ... and the structure mass from M against rho x (element volumes).
V3_MASS_REL = 1e-9
#: V4: exact residual flexibility against the sum over all modes (small FEM), relative to max entry.
V4_REL = 1e-8
#: V5: geometry (attach points m, lines of action, moment arms, rigid-mode gamma): to rounding.
V5_ABS_M = 1e-9
V5_REL = 1e-9
#: V6: open-loop eigenfrequencies with actuators as springs: MASV / Exudyn vs full FEM.
V6_REL = 0.005
#: V6/V8 (free, flight structure): the vehicle's rigid-body modes must sit at zero frequency: their
#: largest frequency relative to the first flexible one (Hz / Hz; Exudyn's finite-difference
#: linearisation leaves ~1e-5 of it).
RIGID_BODY_REL = 1e-3
#: V7: load stiffness, MASV Eq. 52 vs Exudyn static compliance.
V7_REL = 0.005
#: V8: closed-loop eigenvalue frequencies, and frequency responses (magnitude dB, phase deg).
V8_FREQ_REL = 0.01
V8_MAG_DB = 0.5
V8_PHASE_DEG = 3.0
#: V8 compares responses where the transfer is within this many dB of its own peak over the band
#: (deep notches are compared through their frequency, not their depth).
V8_DYNAMIC_RANGE_DB = 40.0
#: V9: small-step time response, Exudyn nonlinear vs MASV linear: RMS error / peak.
V9_RMS_OF_PEAK = 0.02
#: V10: with the exact residual the error must not grow with the cutoff (slack for rounding).
V10_MONOTONE_SLACK = 1e-9
#: V11: pendulum / load-resonance frequencies against the stored baseline.
V11_REL = 0.001
#: V12: apparent notch, MASV with describing-function equivalents vs the notch identified from
#: Exudyn stepped-sine dwells (first-harmonic balance at each dwell's amplitude; 9 dwells 5 % apart
#: fitted by a zero pair).
V12_REL = 0.03
#: V12 limits of the describing functions (first-harmonic balance), stated with the check: a point
#: is "outside the describing-function range" (still compared, reported as a finding) when the
#: load-path deflection is within this many deadband half widths,
V12_DEADBAND_RATIO = 3.0
#: when the Coulomb torque exceeds this fraction of the actuator torque K_ac r^2 theta (stick-slip),
V12_STICK_RATIO = 0.3
#: or when |k_3| d^2 exceeds this fraction of K_ac.
V12_CUBIC_RATIO = 0.3
#: V13 (modal route, issue 11): modes given beside the matrices (Nastran SOL 103) against the
#: project's modes of the same matrices.  Two converged eigensolvers of one matrix pair agree to
#: far better than these; the slack is for what Nastran writes: eigenvalues printed or stored to 7
#: digits and OUGV1 eigenvectors in single precision (pyYeti's inboard OP2 matches its f06 to 5e-7)
#: give frequency errors of a few 1e-7 and MAC defects of about 1e-7 (squared shape errors).
V13_FREQ_REL = 1e-6
#: V13: least MAC (mass-weighted) of each project mode with its paired imported mode.
V13_MAC_MIN = 0.9999
#: V13: stroke participation gamma (SPEC 4.1), largest difference / largest |gamma| (signs aligned).
V13_GAMMA_REL = 1e-4
#: V13: MASV built from the imported modes against MASV from the project's modes: pendulum and
#: load-resonance frequencies (each set includes every mode below the cutoff and the exact residual).
V13_MASV_REL = 1e-6

ALL = {k: v for k, v in globals().items() if k[:1] == "V" and k[1].isdigit()}
