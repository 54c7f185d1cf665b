"""MASV's damped (Kelvin-Voigt) static modes and residual with C = beta K (masv.model, beyond the paper).

Physics stated by the tests:
- a static mode of a stiffness-damped structure whose inertia is negligible at the frequencies of
  interest IS a Kelvin-Voigt element: with the static modes moved far above the band (omega_s and
  their slopes scaled together, so their compliances and load couplings are unchanged) the
  first-order model agrees with the model that keeps them as damped second-order modes, to the
  inertia's share (f / f_s)^2, with gravity, thrust, gimbal springs and dampers on the static modes;
  the paper's quasi-static modes do not (they drop the loss factor beta omega);
- as beta -> 0 (no gimbal damper) the Kelvin-Voigt model tends to the quasi-static one, loaded
  (SPEC 4.5) and paper (Eqs. 52-61), and at zero frequency it is the quasi-static model;
- the residual of the modes not computed is R_res / (1 + s beta): the stroke response of a model
  whose only flexibility is the residual has that closed form.
"""
from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from masv import signals as sig
from masv.frequency import dense_frequency_response, frequency_response
from masv.model import build_masv
from masv.params import rs25_reference
from masv.validation import ValidationError
from tests.modal_factory import random_modal

BETA = 1.6e-4          # s: 0.5 % at 10 Hz, the embedded cases' order


def _damped(md, beta=BETA):
    """``md`` with the ratios of C = beta K: zeta_k = beta omega_k / 2 (0 on the gimbal modes)."""
    return dataclasses.replace(md, zeta=0.5 * beta * md.omega)


def _stiffen_static(md, n_dyn, scale):
    """Modes from ``n_dyn`` on moved up by ``scale`` in frequency with their gamma and slopes scaled
    by ``scale`` too: every compliance gamma^2 / omega^2 and every load coupling psi^T K psi / omega^2
    unchanged, the inertia's share at a given frequency down by scale^2."""
    k = np.arange(md.n_modes) >= n_dyn
    s = np.where(k, scale, 1.0)
    eng = tuple(dataclasses.replace(e, psi_beta=e.psi_beta * s, psi_0=e.psi_0 * s, phi_0=e.phi_0 * s)
                for e in md.engines)
    return dataclasses.replace(md, omega=md.omega * s, gamma=md.gamma * s[:, None], engines=eng)


def _strokes(model, f):
    names = model.actuator_names
    return frequency_response(model, f, [sig.command(a) for a in names], [sig.actuator_signal("x_a", a) for a in names])


@pytest.mark.parametrize("seed", [1, 2])
def test_static_modes_far_above_the_band_are_kelvin_voigt_elements(seed):
    md0 = random_modal(np.random.default_rng(seed))
    n_dyn = md0.n_rigid + 4
    md = _damped(_stiffen_static(md0, n_dyn, 300.0))
    fc = float(0.5 * (md.frequencies_hz[n_dyn - 1] + md.frequencies_hz[n_dyn]))
    a = rs25_reference()[0]
    f = np.geomspace(0.5, 40.0, 120)
    H_ref = _strokes(build_masv(md, a, None, structural_beta=BETA), f)        # every mode dynamic (damped)
    lvl = np.abs(H_ref).max(axis=0)
    kv = build_masv(md, a, fc, condensation="loaded", structural_beta=BETA)
    qs = build_masv(md, a, fc, condensation="loaded")
    assert kv.partition.static.size == md.n_modes - n_dyn and kv.kelvin_voigt and not qs.kelvin_voigt
    err_kv = np.max(np.abs(_strokes(kv, f) - H_ref) / lvl)
    err_qs = np.max(np.abs(_strokes(qs, f) - H_ref) / lvl)
    # inertia share (40 Hz / f_s)^2 < 1e-5 here; the quasi-static modes miss beta omega (up to 4e-2)
    assert err_kv < 1e-5, err_kv
    assert err_qs > 1e-3, err_qs


@pytest.mark.parametrize("condensation", ["loaded", "paper"])
def test_kelvin_voigt_tends_to_the_quasi_static_model_as_beta_vanishes(condensation):
    md = random_modal(np.random.default_rng(5))
    md = dataclasses.replace(md, engines=tuple(dataclasses.replace(e, D_n=np.zeros((3, 3))) for e in md.engines))
    a = rs25_reference()[0]
    fc = float(0.5 * (md.frequencies_hz[md.n_rigid + 3] + md.frequencies_hz[md.n_rigid + 4]))
    f = np.geomspace(0.5, 40.0, 50)
    H_qs = _strokes(build_masv(md, a, fc, condensation=condensation), f)
    H_kv = _strokes(build_masv(md, a, fc, condensation=condensation, structural_beta=1e-13), f)
    assert np.max(np.abs(H_kv - H_qs)) < 1e-7 * np.abs(H_qs).max()


def test_at_zero_frequency_the_kelvin_voigt_model_is_the_quasi_static_one():
    md = _damped(random_modal(np.random.default_rng(6)))
    a = rs25_reference()[0]
    fc = float(0.5 * (md.frequencies_hz[md.n_rigid + 3] + md.frequencies_hz[md.n_rigid + 4]))
    kv = build_masv(md, a, fc, condensation="loaded", structural_beta=BETA)
    qs = build_masv(md, a, fc, condensation="loaded")
    f = np.array([1e-5])
    # tau_ext on the static modes is kept by the Kelvin-Voigt states only: compare the commands' columns
    assert np.allclose(_strokes(kv, f), _strokes(qs, f), rtol=1e-6, atol=0)
    assert np.array_equal(kv.C_s, qs.C_s) and np.array_equal(kv.K_0, qs.K_0)   # the DC quantities of SPEC 4.3


def test_the_residual_is_r_res_over_one_plus_s_beta():
    """The modes not computed, given only as their exact residual R_res / S_res, against the same
    modes kept as damped second-order modes far above the band (no loads: the residual stays
    unloaded, SPEC 4.5): strokes and gimbal angles agree to the inertia's share, the quasi-static
    residual does not."""
    md0 = random_modal(np.random.default_rng(7), gravity=False, thrust=False, gimbal=False, residual=False)
    n_dyn = md0.n_rigid + 4
    md = _damped(_stiffen_static(md0, n_dyn, 300.0))
    hi = np.arange(md.n_modes) >= n_dyn
    g = md.gamma[hi] / md.omega[hi, None] ** 2
    R_res = md.gamma[hi].T @ g
    S_res = np.array([e.psi_tilde[:, hi] @ g for e in md.engines])
    keep = ~hi
    trunc = dataclasses.replace(md, omega=md.omega[keep], zeta=md.zeta[keep], gamma=md.gamma[keep], R_res=R_res,
                                S_res=S_res, engines=tuple(dataclasses.replace(
                                    e, psi_beta=e.psi_beta[:, keep], psi_0=e.psi_0[:, keep], phi_0=e.phi_0[:, keep])
                                    for e in md.engines))
    a = rs25_reference()[0]
    kv = build_masv(trunc, a, None, structural_beta=BETA)
    qs = build_masv(trunc, a, None)
    ref = build_masv(md, a, None, residual=False)
    assert kv.port.A.shape[0] == 5 * md.n_actuators        # hydraulics + the filtered residual forces
    names, engines = md.actuator_names, md.engine_names
    ins = [sig.command(n) for n in names]
    outs = [sig.actuator_signal("x_a", n) for n in names] + [sig.beta(e, c) for e in engines for c in ("pitch", "yaw")]
    f = np.geomspace(0.5, 40.0, 80)
    H_ref = frequency_response(ref, f, ins, outs)
    lvl = np.abs(H_ref).max(axis=0)
    err_kv = np.max(np.abs(frequency_response(kv, f, ins, outs) - H_ref) / lvl)
    err_qs = np.max(np.abs(frequency_response(qs, f, ins, outs) - H_ref) / lvl)
    assert err_kv < 1e-5, err_kv
    assert err_qs > 1e-3, err_qs


def test_structural_beta_is_validated():
    md = random_modal(np.random.default_rng(8))
    with pytest.raises(ValidationError, match="structural_beta"):
        build_masv(md, rs25_reference()[0], 50.0, structural_beta=-1e-4)
    # beta = 0 is the paper's quasi-static form, exactly
    p, q = build_masv(md, rs25_reference()[0], 50.0), build_masv(md, rs25_reference()[0], 50.0, structural_beta=0.0)
    assert not q.kelvin_voigt and np.array_equal(p.ss.A, q.ss.A)
