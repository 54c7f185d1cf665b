"""V8's response target: direct strokes within 0.2 dB / 1 deg wherever within 40 dB of the peak.

Physics stated by the tests (single engine, quick settings, damped, K_n, D_n, gravity):
- what limits MASV's direct stroke response is the quasi-static treatment of the static modes, not
  the residual: the elastic mode that carries the largest share of the actuators' structural
  compliance ``gamma_k^2 / omega_k^2`` (per actuator its attachment mode, 203-204 Hz, 41 % of the
  compliance) loses its inertia below ``f_c``; made dynamic, MASV agrees with its all-dynamic model (and the all-dynamic
  model converges in the number of FEM modes);
- V8 reports the per-path agreement (table ``direct_paths``) and, at 0.2 dB, fails a 0.3 dB gain
  error seeded on one direct path of the Exudyn linearisation and nothing else.
"""
from __future__ import annotations

import dataclasses

import control
import numpy as np
import pytest

from masv import signals as sig
from masv.frequency import frequency_response
from verification import tolerances as tol


@pytest.fixture(scope="module")
def engine():
    from verification.cases import load_case
    from verification.formulations import build

    case = load_case("single-engine")
    return build(case, case.settings(True), kinematics=False)


def _direct(f):
    names = [a.name for a in f.hardware.actuators]
    return [sig.command(n) for n in names], [sig.actuator_signal("x_a", n) for n in names]


def _worst_db(f, H_ref, H) -> float:
    from verification.compare import response_differences

    n = H.shape[1]
    return max(response_differences(H_ref[:, j, j], H[:, j, j], tol.V8_DYNAMIC_RANGE_DB)[0] for j in range(n))


def test_direct_path_row_measures_the_seeded_error_within_the_dynamic_range():
    from verification.suite.closed_loop import direct_path_row

    f = np.geomspace(0.5, 30.0, 300)
    s = 2j * np.pi * f
    w = 2 * np.pi * 9.0
    H = w**2 / (s**2 + 2 * 0.01 * w * s + w**2)
    # 0.3 dB and 0.5 deg everywhere, and a 10 dB error far below the peak (outside 40 dB): not counted
    bad = H * 10 ** (0.3 / 20) * np.exp(1j * np.radians(0.5))
    low = np.abs(H) < np.abs(H).max() * 10 ** (-tol.V8_DYNAMIC_RANGE_DB / 20)
    assert low.any()
    bad[low] *= 10 ** (10 / 20)
    label, db, f_db, deg, f_deg = direct_path_row(f, H, bad, "p")
    assert label == "p" and db == pytest.approx(0.3, abs=1e-9) and deg == pytest.approx(0.5, abs=1e-9)


def test_the_attachment_mode_limits_the_condensation_and_the_cutoff_lies_above_it(engine):
    """The mode with the largest compliance share lies between 100 Hz and the case's f_c: with it
    static (f_c = 100 Hz) the direct strokes are off the all-dynamic model by more than the
    target; with it dynamic (the case's f_c) by less than a tenth of it."""
    from verification.formulations import build_masv_model

    f = engine
    md, hw, st = f.modal, f.hardware, f.settings
    el = np.flatnonzero(np.arange(md.n_modes) >= md.n_rigid)
    c = md.gamma[el] ** 2 / md.omega[el, None] ** 2                 # (elastic modes, actuators)
    share = c / (c.sum(0) + np.diag(md.R_res))
    k = el[np.argmax(share, axis=0)]                                 # per actuator: its attachment mode
    f_k = md.frequencies_hz[k]
    assert np.all(share.max(0) > 0.2) and np.all((100.0 < f_k) & (f_k < st.cutoff_hz))   # measured 41 % at 203-204 Hz
    freqs = np.geomspace(st.band_hz[0], st.band_hz[1], 300)
    ins, outs = _direct(f)
    H_all = frequency_response(build_masv_model(md, hw, st, cutoff_hz=None), freqs, ins, outs)
    def err(fc):
        return _worst_db(f, H_all, frequency_response(build_masv_model(md, hw, st, cutoff_hz=fc), freqs, ins, outs))

    assert err(100.0) > tol.V8_MAG_DB                 # measured 0.29 dB
    # those modes make the difference: static just below them, dynamic just above them
    assert err(f_k.min() * 0.999) > tol.V8_MAG_DB and err(f_k.max() * 1.001) < 0.1 * tol.V8_MAG_DB
    assert f.masv.cutoff_hz > f_k.max() and _worst_db(f, H_all, frequency_response(f.masv, freqs, ins, outs)) < 0.1 * tol.V8_MAG_DB


def test_the_all_dynamic_model_converges_in_the_number_of_fem_modes(engine):
    """The residual (exact in statics, unloaded, no inertia) is not what limits the target: with
    every computed mode dynamic, 24 and 40 FEM modes give the same direct strokes to 0.02 dB."""
    from fem_models.modes import compute_modal_data
    from verification.formulations import build_masv_model

    f = engine
    hw, st = f.hardware, f.settings
    freqs = np.geomspace(st.band_hz[0], st.band_hz[1], 300)
    ins, outs = _direct(f)
    H = {}
    for n in (24, 40):
        md = compute_modal_data(f.system, hw, n_modes=f.system.n_rigid + n, zeta=0.0, residual=True)
        md = dataclasses.replace(md, zeta=f.damping.modal_ratios(md.omega))
        H[n] = frequency_response(build_masv_model(md, hw, st, cutoff_hz=None), freqs, ins, outs)
    assert _worst_db(f, H[40], H[24]) < 0.1 * tol.V8_MAG_DB      # measured 0.001 dB


def test_v8_fails_a_seeded_0p3_db_error_on_one_direct_path(engine):
    from verification.checks import CaseResult
    from verification.suite.closed_loop import v8

    f = engine
    res = CaseResult("t")
    v8(f, res)
    direct = [c for c in res.checks if c.unit in ("dB", "deg") and c.quantity.startswith("x_a[")]
    assert direct and all(c.passed for c in direct), [(c.quantity, c.error) for c in direct if not c.passed]
    rows = res.tables["direct_paths"]["rows"]
    assert len(rows) == len(f.hardware.actuators) and max(r[1] for r in rows) < tol.V8_MAG_DB
    # the Exudyn stroke output of the first actuator 0.3 dB too large
    ss = f.linear.ss
    o = ss.output_labels.index(sig.actuator_signal("x_a", f.hardware.actuators[0].name))
    C, D = ss.C.copy(), ss.D.copy()
    C[o] *= 10 ** (0.3 / 20)
    D[o] *= 10 ** (0.3 / 20)
    bad = control.ss(ss.A, ss.B, C, D, states=ss.state_labels, inputs=ss.input_labels, outputs=ss.output_labels)
    res = CaseResult("t")
    v8(dataclasses.replace(f, linear=dataclasses.replace(f.linear, ss=bad)), res)
    failed = [c.quantity for c in res.checks if not c.passed and c.unit == "dB"]
    first = f"x_a[{f.hardware.actuators[0].name}]/i_c[{f.hardware.actuators[0].name}] magnitude"
    assert first in failed
    assert all(q.startswith(f"x_a[{f.hardware.actuators[0].name}]") for q in failed), failed


def test_the_condensation_finding_names_the_largest_static_share(engine):
    """At f_c = 100 Hz the attachment modes are static and named (41 %); at the case's f_c the
    largest static share is far smaller."""
    from masv.partition import partition_modes
    from verification.suite.condensation import largest_static_share

    md = engine.modal
    k, hz, share, name = largest_static_share(md, partition_modes(md, 100.0))
    assert 200.0 < hz < engine.settings.cutoff_hz and share > 0.2 and name in md.actuator_names
    assert largest_static_share(md, engine.masv.partition)[2] < 0.05
    assert largest_static_share(md, partition_modes(md, None)) is None
