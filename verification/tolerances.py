"""Every tolerance of the verification matrix (SPEC Section 8), in one place.

Tolerances are never loosened to make a case pass: a failing check is a finding to explain.  Each
value is set from the accuracy the method guarantees (or the agreement measured on the embedded
cases) with a stated margin, and from the size of the faults it must catch.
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
#: V4, the gimbal ports (SPEC 4.6): modes + residual vectors against the dense all-mode sum of the
#: gimbal rows (rotations and translations of very different size).  The dense reference's own
#: rounding is the limit: measured 9.0e-11 on the clamped single engine, 1.5e-8 on the free one
#: (its 8 zero eigenvalues) and 6e-8 with the RBE3 fitting (tests/test_fem_modes.py).
V4_PORT_REL = 1e-7
#: V5: geometry (attach points m, lines of action, moment arms, rigid-mode gamma): to rounding.
V5_ABS_M = 1e-9
V5_REL = 1e-9
#: V6: open-loop eigenfrequencies with actuators as springs, against the full FE model.  Exudyn:
#: the Craig-Bampton body reproduces the spring modes to the truncation of its fixed-interface
#: modes (measured 2e-6 to 7e-6 on single-engine, quick and default); 1e-4 keeps a factor >= 14 and
#: catches a flipped gravity-stiffness sign (0.135 % on the pendulum modes) by a factor 13.
V6_REL_EXUDYN = 1e-4
#: MASV: limited by the quasi-static modes above f_c (their inertia is neglected: 3.8e-4 on the
#: single-engine pendulum modes at f_c = 100 Hz); compared only below V6_CUTOFF_FRACTION f_c
#: (verification.suite.structure).  1e-3 keeps a factor 2.6 and still catches the flipped
#: gravity sign (0.135 %).
V6_REL_MASV = 1e-3
#: V7: load stiffness, MASV Eq. 52 vs Exudyn static compliance.  Both are exact static
#: compliances of the same FE model (MASV: one sparse LU with inertia relief; Exudyn: the
#: Craig-Bampton static modes, exact for loads at the interfaces); the difference is the finite
#: differences of the linearisation (measured 1.0e-6 single-engine, 1.4e-5 core stage).  1e-4:
#: a factor 7 above the largest.  With loads both sides carry the loads' stiffness
#: (verification.suite.structure.loaded_load_compliance): single-engine 5.4e-9 (the 1.0e-6 above
#: was its gravity stiffness, on the Exudyn side only); hot fire --quick 0.13-0.25 % before that
#: (the 1.86 MN thrust stiffness on one side only), 0.015-0.018 % with it on both: still above
#: V7_REL, left open (the thrust on the modes not computed: MASV's residual carries no loads).
V7_REL = 1e-4
#: V6/V8 (free, flight structure): the vehicle's rigid-body modes must sit at zero frequency: their
#: largest frequency relative to the first flexible one (Hz / Hz; Exudyn's finite-difference
#: linearisation leaves ~1e-5 of it).
RIGID_BODY_REL = 1e-3
#: V8: closed-loop eigenvalue frequencies, and frequency responses (magnitude dB, phase deg).
V8_FREQ_REL = 0.01
#: The response target, 0.2 dB / 1 deg wherever within V8_DYNAMIC_RANGE_DB of the peak.
#: What limited the agreement was MASV's quasi-static static modes: at f_c = 100 Hz
#: the actuator-attachment modes at 203-240 Hz (20-41 % of each actuator's structural compliance)
#: lose their inertia, which shifts the 0.5 %-damped load resonance by ~2e-4 and the direct strokes
#: by 0.21-0.34 dB near 9.7 Hz.  With the embedded cases' f_c = 250 Hz above them (measured on all
#: four FEM cases, default and --quick) the direct paths agree to <= 0.034 dB / 0.20 deg and the
#: gimbal-angle paths to <= 0.029 dB / 0.28 deg: a factor >= 5.8 in magnitude and >= 3.5 in phase;
#: a 0.3 dB error on one direct path fails (tests/test_v8_response_target.py).
V8_MAG_DB = 0.2
V8_PHASE_DEG = 1.0
#: V8: closed-loop damping ratios |zeta_MASV - zeta_Exudyn| of the matched eigenvalues (absolute).
#: Measured undamped (zeta = 0): <= 1.5e-4 single-engine quick, <= 1e-4 core stage; the gimbal
#: damper D_n of the embedded hardware alone is ~1e-2 at the load resonance, the structural
#: damping 5e-3.  5e-4 keeps a factor >= 3 over the measured agreement and fails a missing D_n or
#: a structural damping off by 10 %.
V8_ZETA_ABS = 5e-4
#: V8: cross-coupling stroke paths x_a[k]/i_c[j] (k != j) are measured against the DIRECT path's
#: level: max |H_Exudyn - H_MASV| / max |H_direct,j| over the band (relative dB on a transfer 60 dB
#: below the direct response turns red or green by accident).  1e-3 (-60 dB of the direct level):
#: the single-engine cross path differs by 7e-5 of the direct level (0.39 dB on a path at -55.7 dB),
#: so the margin is a factor >= 10, and a cross path that is wrong by more than 0.1 % of what the
#: actuator does to itself fails.
V8_CROSS_OF_DIRECT = 1e-3
#: V8 compares responses where the transfer is within this many dB of its own peak over the band
#: (deep notches are compared through their frequency, not their depth).
V8_DYNAMIC_RANGE_DB = 40.0
#: V9: small-step time response, Exudyn nonlinear vs MASV linear: RMS error / peak.
V9_RMS_OF_PEAK = 0.02
#: V10: with the exact residual the error must not grow with the cutoff (slack for rounding).
V10_MONOTONE_SLACK = 1e-9
#: V10, FEM mode count, every computed mode dynamic: the error must not grow with the count beyond
#: this fraction of itself plus this absolute floor (rounding of the eigen-solutions: the errors
#: reach 1e-8 and below).
V10_MODES_SLACK = 1e-3
V10_MODES_FLOOR = 1e-8
#: V10: the exact residual must be MORE accurate than truncation at every cutoff: its error at most
#: 1/V10_RESIDUAL_GAIN of truncation's (measured ratios 1.4 at 60 Hz and 2.3 at 100-200 Hz on
#: single-engine quick).  With the residual removed the ratio is exactly 1 and the check fails.
V10_RESIDUAL_GAIN = 1.25
#: V11: pendulum / load-resonance frequencies against the stored baseline.  A regression of a
#: deterministic computation (seeded ARPACK, measured reproduction 1e-14): 1e-6 leaves room for
#: other BLAS/LAPACK builds and still separates two actuators whose antiresonances differ by 4.5e-5
#: (single-engine pitch/yaw; a swap of their names must fail).
V11_REL = 1e-6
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
#: or when |k_3| d^2 exceeds this fraction of K_ac,
V12_CUBIC_RATIO = 0.3
#: or, with friction and the bearing both on and MASV without its gimbal block node (an undamped
#: case whose block mode is static: verification.describing_model.block_node_holds), when the
#: friction's equivalent damping c_eq w exceeds this fraction of K_b: MASV then puts c_eq across the
#: engine (after the bearing), Exudyn's friction acts on the gimbal block (before it); with a
#: massless block the engine sees the Maxwell element c K_b / (K_b + s c) and the actuator torque
#: times K_b / (K_b + s c), which differ from MASV's by O(c w / K_b).  With the block node (the
#: default) MASV has Exudyn's topology and this limit does not apply.
V12_BEARING_FRICTION_RATIO = 0.05
#: V13 (modal route): modes given beside the matrices (Nastran SOL 103) against the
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

#: Loop-break margin requirement (not a tolerance between formulations): the classic
#: flight-control 6 dB / 30 deg (the paper states no number).  A loop break below it is a warning
#: finding of a case (``suite.stability.margin_findings``), and the default requirement of a
#: tolerated sweep sample (``sweep.report.octave_verdict``).  Margins are distances of the
#: crossings from -1 (``masv.margins``), never negative: instability is judged from the
#: closed-loop eigenvalues (the critical "UNSTABLE" finding), not from a margin's sign.
REQUIRED_GAIN_MARGIN_DB = 6.0
REQUIRED_PHASE_MARGIN_DEG = 30.0

ALL = {k: v for k, v in globals().items() if k[:1] == "V" and k[1].isdigit()}
