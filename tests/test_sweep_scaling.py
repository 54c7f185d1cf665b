"""The load-stiffness scale and thrust applied to the modal data (verification.sweep.variant)
against a FEM rebuilt with Young's modulus times s and the thrust in the hardware; and the octave
verdict on tables whose answer is known."""
import dataclasses

import numpy as np
import pytest

from masv.analysis import load_resonance_modes, loop_break_margins, pendulum_modes
from masv.model import build_masv
from masv.partition import load_stiffness
from verification.cases import load_case
from verification.sweep.report import F_L, GM, PM, STABLE, octave_verdict, verdict_text
from verification.sweep.spec import spec_from_dict
from verification.sweep.variant import apply, sample_model, structural_variant

S = 1.7
THRUST = 1.2e6


@pytest.fixture(scope="module")
def built():
    case = load_case("single-engine")
    # coarse and few modes: the identity holds on any mesh
    st = dataclasses.replace(case.settings(True), maxh=0.3, fem_modes=10, cutoff_hz=60.0)
    base = structural_variant(case, st)
    hw = case.hardware
    mat = hw.structure.material
    hw2 = dataclasses.replace(hw, engines=tuple(dataclasses.replace(e, thrust=THRUST) for e in hw.engines),
                              structure=dataclasses.replace(hw.structure, material=dataclasses.replace(mat, E=mat.E * S)))
    rebuilt = structural_variant(dataclasses.replace(case, hardware=hw2), st)
    spec = spec_from_dict({"parameter": [{"name": "load_stiffness_scale", "distribution": "grid", "values": [S]},
                                         {"name": "thrust", "distribution": "grid", "values": [THRUST]}]})
    return base, rebuilt, spec.parameters


def test_scaled_modal_data_is_the_rebuilt_fem(built):
    base, rebuilt, params = built
    md, _, _ = apply(base, params, [S, THRUST])
    ref = rebuilt.modal
    n_r = ref.n_rigid
    assert md.n_rigid == n_r
    np.testing.assert_allclose(md.omega[n_r:], ref.omega[n_r:], rtol=1e-8)        # omega -> sqrt(s) omega
    np.testing.assert_allclose(md.omega[n_r:], np.sqrt(S) * base.modal.omega[n_r:], rtol=1e-14)
    np.testing.assert_allclose(md.R_res, ref.R_res, rtol=1e-6, atol=1e-9 * np.abs(ref.R_res).max())   # R_res / s
    # S_res is rounding with the gimbal residual vectors (SPEC 4.6): compare on the scale of the gimbal's static gain
    el = slice(n_r, None)
    S_scale = max(np.abs(e.psi_tilde[:, el] @ (ref.gamma[el] / ref.omega[el, None] ** 2)).max() for e in ref.engines)
    np.testing.assert_allclose(md.S_res, ref.S_res, rtol=1e-6, atol=1e-9 * S_scale)
    # shapes are the same up to the sign of each elastic mode: compare |gamma|
    np.testing.assert_allclose(np.abs(md.gamma), np.abs(ref.gamma), rtol=1e-6, atol=1e-9 * np.abs(ref.gamma).max())
    assert [e.thrust for e in md.engines] == [THRUST] * len(ref.engines) == [e.thrust for e in ref.engines]


def test_scaled_masv_model_is_the_rebuilt_one(built):
    base, rebuilt, params = built
    m_sweep = sample_model(base, params, [S, THRUST])
    from verification.formulations import stiffness_beta

    # the cutoff follows the structure (variant.apply: f_c -> sqrt(s) f_c, the same modes dynamic)
    m_ref = build_masv(rebuilt.modal, rebuilt.actuators, cutoff_hz=rebuilt.cutoff_hz * np.sqrt(S), residual=rebuilt.residual,
                       condensation=rebuilt.condensation,
                       structural_beta=stiffness_beta(rebuilt.modal) if rebuilt.damped_static else None)
    assert m_sweep.n_dynamic == m_ref.n_dynamic
    n = m_ref.modal.n_rigid
    for f in (pendulum_modes, load_resonance_modes):
        np.testing.assert_allclose(f(m_sweep, n).frequencies_hz, f(m_ref, n).frequencies_hz, rtol=1e-8)
    np.testing.assert_allclose(m_sweep.C_s, m_ref.C_s, rtol=1e-6)        # C_s -> C_s / s: K_s -> s K_s (Eq. 52)
    a, b = loop_break_margins(m_sweep, 0), loop_break_margins(m_ref, 0)
    assert a.gain_margin_db == pytest.approx(b.gain_margin_db, abs=1e-5)
    # Eq. 52 with every elastic mode static: K_s of the unscaled structure times s (at a fixed f_c
    # the partition moves, since the frequencies scale)
    md, _, _ = apply(base, params, [S, THRUST])
    np.testing.assert_allclose(load_stiffness(md, 1e-9), S * load_stiffness(base.modal, 1e-9), rtol=1e-12)


def _row(f, pm, gm=10.0, stable=True):
    return {F_L: f, PM: pm, GM: gm, STABLE: stable, "error": ""}


def test_octave_verdict_on_known_tables():
    f = np.linspace(4.0, 15.0, 45)
    good = [_row(x, 30.0) for x in f]
    v = octave_verdict(good)
    assert v["holds"] and v["holds_strict"] and v["tolerated_range_hz"] == [4.0, 15.0]
    assert v["lower_edge_hz"] is None and v["upper_edge_hz"] is None
    # phase margin below the 30 deg requirement under 6.5 Hz: holds over "about" 6-12 Hz (6.6-10.9),
    # not strictly; the lower edge is bracketed by the last failing and the first tolerated sample
    low = [_row(x, 30.0 if x > 6.5 else 29.0) for x in f]
    v = octave_verdict(low)
    assert v["holds"] and not v["holds_strict"]
    lo_edge = [f[f <= 6.5][-1], f[f > 6.5][0]]
    assert v["tolerated_range_hz"][0] == pytest.approx(lo_edge[1]) and v["lower_edge_hz"] == pytest.approx(lo_edge)
    assert "resolution 0.25 Hz" in verdict_text(v)
    assert v["min_pm_deg"] == 29.0
    # the same table with a 0 deg requirement: tolerated everywhere
    assert octave_verdict(low, required_pm_deg=0.0)["holds_strict"]
    # the gain margin requirement: 5.9 dB < 6 dB fails, 6 dB is met
    assert not octave_verdict([_row(x, 30.0, gm=5.9) for x in f])["holds"]
    assert octave_verdict([_row(x, 30.0, gm=6.0) for x in f])["holds_strict"]
    # an unstable sample at 9 Hz breaks it, whatever its margins
    mid = [_row(x, 80.0, gm=20.0, stable=abs(x - 9.0) > 0.2) for x in f]
    v = octave_verdict(mid)
    assert not v["holds"] and v["failing_samples"] == sum(abs(x - 9.0) <= 0.2 for x in f)
    # a sweep that never reaches 12 Hz cannot confirm the claim
    short = octave_verdict([_row(x, 30.0) for x in np.linspace(5, 9, 20)])
    assert not short["holds"] and not short["band_sampled"]
    assert "NOT CHECKED" in verdict_text(short)
    assert "HOLDS over 6-12 Hz" in verdict_text(octave_verdict(good))


@pytest.mark.parametrize("key,value", [("required_phase_margin_deg", -1.0), ("required_gain_margin_db", float("inf")),
                                       ("required_gain_margin_db", "6 dB")])
def test_bad_margin_requirement_names_its_field(key, value):
    from masv.validation import ValidationError
    from verification.sweep.spec import spec_from_dict

    with pytest.raises(ValidationError) as e:
        spec_from_dict({"sweep": {key: value}, "parameter": [
            {"name": "load_stiffness_scale", "distribution": "uniform", "low": 0.5, "high": 2.0}]})
    assert e.value.field == f"sweep.{key}"
