"""Every static condensation form carries what SPEC 4.5 says it must.

- The quasi-static forms (the paper's Eqs. 52-61 and the loaded one of SPEC 4.5) give the static
  modes no rate of their own: the gimbal damper acts on the dynamic part only, so the modal
  damping block of the state matrix is ``-D_eff`` with the symmetric
  ``D_eff = diag(2 zeta omega)_d + sum_e psi_tilde_d^T D_n psi_tilde_d``, written out here from the
  modal data.
- An external gimbal torque ``tau_ext`` loads the static modes like an actuator force in every
  form, quasi-static and Kelvin-Voigt: at (nearly) zero frequency, where a static condensation is
  exact, the response to ``tau_ext`` of each form equals the all-dynamic model's (without loads,
  where the paper's form is exact too; with thrust and gravity for the loaded forms).
"""
from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from masv import signals as sig
from masv.frequency import frequency_response
from masv.model import build_masv
from masv.params import rs25_reference
from tests.modal_factory import random_modal


def _cutoff(md, n_dynamic_elastic=3) -> float:
    f = md.frequencies_hz[md.n_rigid:]
    return float(0.5 * (f[n_dynamic_elastic - 1] + f[n_dynamic_elastic]))


def _unloaded(md):
    """The same modal data without gravity, thrust and gimbal spring (K_tilde = 0), damper kept."""
    engines = tuple(dataclasses.replace(e, thrust=0.0, K_n=np.zeros((3, 3))) for e in md.engines)
    return dataclasses.replace(md, gravity=np.zeros(3), engines=engines)


@pytest.mark.parametrize("condensation", ["paper", "loaded"])
def test_quasi_static_forms_damp_the_dynamic_modes_only(condensation):
    md = random_modal(np.random.default_rng(11), residual=True)
    model = build_masv(md, rs25_reference()[0], _cutoff(md), condensation=condensation)
    dyn = model.partition.dynamic
    assert model.partition.static.size > 0 and any(np.any(e.D_n) for e in md.engines)
    D_eff = np.diag(2 * md.zeta[dyn] * md.omega[dyn])
    for e in md.engines:
        pt = (e.psi_beta - e.psi_0)[:, dyn]
        D_eff = D_eff + pt.T @ e.D_n @ pt
    m, J = md.n_actuators, dyn.size
    rate = slice(4 * m + J, 4 * m + 2 * J)
    block = model.ss.A[rate, rate]
    np.testing.assert_allclose(block, -D_eff, rtol=0, atol=1e-12 * np.abs(D_eff).max())


@pytest.mark.parametrize("form", ["paper", "loaded", "paper-kv", "loaded-kv"])
def test_tau_ext_loads_the_static_modes_in_every_form(form):
    """Response to an engine torque at 1e-4 Hz against the all-dynamic model: ``(f / f_s)^2`` of
    the static modes' inertia is below 1e-10, so every form must agree to 1e-7."""
    md = random_modal(np.random.default_rng(12), residual=False)
    condensation, kv = form.split("-")[0], form.endswith("-kv")
    if condensation == "paper":
        md = _unloaded(md)             # the paper's form drops K_tilde on the static modes: exact only without
    a = rs25_reference()[0]
    ins = [sig.torque("E1", "x"), sig.torque("E2", "y")]
    outs = ([sig.actuator_signal("x_a", n) for n in md.actuator_names]
            + [sig.beta("E1", "pitch"), sig.beta("E2", "yaw")])
    f = np.array([1e-4])
    H = frequency_response(build_masv(md, a, None), f, ins, outs)
    model = build_masv(md, a, _cutoff(md), condensation=condensation, structural_beta=1e-4 if kv else None)
    assert model.partition.static.size > 0 and model.kelvin_voigt == kv
    Hc = frequency_response(model, f, ins, outs)
    # the static modes' share is what the test is about: without them the response is visibly off
    H_trunc = frequency_response(build_masv(md.truncated(model.partition.dynamic.size), a, None), f, ins, outs)
    assert np.max(np.abs(H_trunc - H)) / np.max(np.abs(H)) > 1e-4
    assert np.max(np.abs(Hc - H)) / np.max(np.abs(H)) < 1e-7


def test_static_displacement_carries_tau_ext():
    """``eta_s = A^-1 (Gamma_s f + psi_beta,s^T tau - K_tilde_sd eta_d)`` (SPEC 4.5) with
    ``A = Omega_s^2`` and ``K_tilde = 0``: a torque alone gives ``psi_beta,s^T tau / omega_s^2``."""
    md = _unloaded(random_modal(np.random.default_rng(13), residual=False))
    part = build_masv(md, rs25_reference()[0], _cutoff(md)).partition
    s = part.static
    tau = np.array([3.0, -2.0, 0.5, 1.0, 4.0, -1.5])
    eta = part.static_displacement(np.zeros(md.n_actuators), np.zeros(part.dynamic.size), tau)
    expect = sum(e.psi_beta[:, s].T @ tau[3 * i:3 * i + 3] for i, e in enumerate(md.engines)) / md.omega[s] ** 2
    np.testing.assert_allclose(eta, expect, rtol=1e-12)
