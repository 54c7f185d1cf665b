"""Loaded static condensation (SPEC 4.5) against the paper's (Eqs. 52-61) and the all-dynamic model.

Physics stated by the tests:
- with ``K_tilde = 0`` the loaded condensation IS Section 4.2 (identical matrices);
- the quasi-static static-mode displacements satisfy their equation of motion
  ``(Omega_s^2 + K_tilde_ss) eta_s = Gamma_s f - K_tilde_sd eta_d`` (a residual check, pyyeti's habit),
  with ``K_tilde`` assembled here from the modal slopes, not taken from the partition;
- a static condensation is exact in statics: at (nearly) zero frequency the loaded model's response
  equals the all-dynamic model's, with thrust and gravity; the paper's is off by the load stiffness
  of the static modes.
"""
from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from masv import signals as sig
from masv.frequency import frequency_response
from masv.model import build_masv
from masv.params import rs25_reference
from masv.partition import partition_modes
from masv.physics import follower_thrust_stiffness, gravity_stiffness
from masv.validation import ValidationError
from tests.modal_factory import random_modal


def _k_tilde(md) -> np.ndarray:
    """K_tilde of SPEC 4.2 written out from the modal slopes (every computed mode)."""
    K = np.zeros((md.n_modes, md.n_modes))
    for e in md.engines:
        pt, pb = e.psi_tilde, e.psi_beta
        K += pt.T @ e.K_n @ pt + pb.T @ gravity_stiffness(e.mass, md.gravity, e.r_cg) @ pb
        K += e.phi_0.T @ follower_thrust_stiffness(e.thrust, e.u0) @ pb
    return K


def _cutoff(md, n_dynamic_elastic=3) -> float:
    """A cutoff (Hz) between the n-th and (n+1)-th elastic modes."""
    f = md.frequencies_hz[md.n_rigid:]
    return float(0.5 * (f[n_dynamic_elastic - 1] + f[n_dynamic_elastic]))


def test_without_load_stiffness_the_loaded_condensation_is_the_papers_exactly():
    md = random_modal(np.random.default_rng(3), gravity=False, thrust=False, gimbal=False)
    assert not np.any(_k_tilde(md))
    a = rs25_reference()[0]
    fc = _cutoff(md)
    p, q = build_masv(md, a, fc, condensation="paper"), build_masv(md, a, fc, condensation="loaded")
    for x, y in ((p.ss.A, q.ss.A), (p.ss.B, q.ss.B), (p.ss.C, q.ss.C), (p.ss.D, q.ss.D), (p.C_s, q.C_s), (p.S, q.S)):
        assert np.array_equal(x, y)


def test_loaded_condensation_tends_to_the_papers_as_the_loads_vanish():
    md = random_modal(np.random.default_rng(4))
    eps = 1e-9                     # loads scaled down: the difference is first order in them
    small = dataclasses.replace(md, gravity=np.asarray(md.gravity) * eps, engines=tuple(
        dataclasses.replace(e, thrust=e.thrust * eps, K_n=e.K_n * eps) for e in md.engines))
    a, fc = rs25_reference()[0], _cutoff(md)
    p, q = build_masv(small, a, fc, condensation="paper"), build_masv(small, a, fc, condensation="loaded")
    assert q.condensation == "loaded"
    np.testing.assert_allclose(q.C_s, p.C_s, rtol=1e-6, atol=0)
    np.testing.assert_allclose(q.ss.A, p.ss.A, rtol=1e-6, atol=1e-6 * np.abs(p.ss.A).max())


def test_static_modes_satisfy_their_equation_of_motion():
    md = random_modal(np.random.default_rng(5))
    part = partition_modes(md, _cutoff(md), condensation="loaded")
    d, s = part.dynamic, part.static
    Kt = _k_tilde(md)
    rng = np.random.default_rng(6)
    f, eta_d = rng.normal(size=md.n_actuators) * 1e4, rng.normal(size=d.size) * 1e-3
    eta_s = part.static_displacement(f, eta_d)
    lhs = (np.diag(md.omega[s] ** 2) + Kt[np.ix_(s, s)]) @ eta_s
    rhs = md.gamma[s] @ f - Kt[np.ix_(s, d)] @ eta_d
    assert np.linalg.norm(lhs - rhs) <= 1e-12 * np.linalg.norm(rhs)
    # and the condensed maps are the substitution of eta_s into the dynamic rows and the stroke
    np.testing.assert_allclose(part.Gamma_out.T @ eta_d + (part.C_s - (md.R_res if part.residual else 0)) @ f,
                               md.gamma[d].T @ eta_d + md.gamma[s].T @ eta_s, rtol=1e-12,
                               atol=1e-12 * np.abs(md.gamma[s].T @ eta_s).max())
    load_on_d = -Kt[np.ix_(d, s)] @ eta_s + md.gamma[d] @ f
    np.testing.assert_allclose(part.Gamma_in @ f + Kt[np.ix_(d, s)] @ part.P @ eta_d, load_on_d, rtol=1e-10,
                               atol=1e-12 * np.abs(load_on_d).max())


@pytest.mark.parametrize("seed", [7, 8])
def test_static_response_of_the_loaded_condensation_equals_the_all_dynamic_model(seed):
    """At 1e-4 Hz (inertia of the static modes negligible: (f/f_s)^2 < 1e-10) the response to an
    external engine torque and to a command, with thrust and gravity, equals the all-dynamic
    model's to 1e-7 with the loaded condensation; the paper's misses the load stiffness of the
    static modes (measured 3.3e-5 of the largest response for seed 7: more than 1e-5)."""
    md = random_modal(np.random.default_rng(seed), residual=False)
    a, fc = rs25_reference()[0], _cutoff(md)
    full = build_masv(md, a, None)
    ins = [sig.torque("E1", "x"), sig.command(md.actuator_names[0])]
    outs = [sig.actuator_signal("x_a", n) for n in md.actuator_names] + [sig.beta("E1", "pitch")]
    f = np.array([1e-4])
    H = frequency_response(full, f, ins, outs)
    err = {}
    for c in ("paper", "loaded"):
        Hc = frequency_response(build_masv(md, a, fc, condensation=c), f, ins, outs)
        err[c] = np.max(np.abs(Hc - H)) / np.max(np.abs(H))
    assert err["loaded"] < 1e-7
    assert err["paper"] > 1e-5 and err["paper"] > 100 * err["loaded"]


def test_condensation_is_validated():
    md = random_modal(np.random.default_rng(9))
    with pytest.raises(ValidationError, match="condensation"):
        build_masv(md, rs25_reference()[0], 50.0, condensation="Loaded")


@pytest.fixture(scope="module")
def hotfire_quick():
    """The embedded hot-fire case with its --quick settings, damped as the suite runs it (SPEC 4.4:
    C = beta K, 0.5 % at the load resonance; a real FE model: four engines at 1.86 MN, eight
    actuators); about 60 s on an idle 2-core machine."""
    from verification.cases import load_case
    from verification.formulations import build, static_damping_of

    import dataclasses

    case = load_case("core-stage-hotfire")
    # 24 FEM modes (the quick case had 24 until it took the default's 40, see its [quick]): the
    # static set is then the modes from f_c to ~150 Hz, whose thrust stiffness is what the paper's
    # condensation drops.  With 40 modes the static set reaches higher and the loaded condensation
    # differs from all-dynamic by 0.25 / 0.05 / 0.15 dB (measured): the static modes' neglected
    # inertia (paper Section 4), not the thrust; V8 compares with Exudyn, not with this reference.
    # f_c = 100 Hz, the case's cutoff when this was measured (the case's 250 Hz, above the
    # actuator-attachment modes, would leave no static modes among 24: docs/guide/choices.md).
    # Eigenmodes only (no gimbal residual vectors, SPEC 4.6): the vectors would join the static set
    # with the gimbal ports' compliance, and their neglected inertia (0.44 dB on x_a[E1-yaw],
    # measured) would mask the thrust terms this test is about.
    st = dataclasses.replace(case.settings(True), fem_modes=24, cutoff_hz=100.0, gimbal_residual=False)
    f = build(case, st, exudyn=False, kinematics=False)
    return f.hardware, st, f.modal, static_damping_of(f.modal, st)


@pytest.mark.slow
def test_hot_fire_cross_paths_loaded_condensation_agrees_with_all_dynamic_paper_does_not(hotfire_quick):
    """V8's cross paths of the hot-fire case at f_c = 100 Hz, against MASV with every
    computed mode dynamic (the exact residual static in all), where within 40 dB of the path's peak:
    the loaded condensation within 0.1 dB, the paper's not (the thrust stiffness of the static modes
    dropped).  Damped (beta = 1.76e-4 s) with the Kelvin-Voigt static modes, measured: loaded
    0.025 / 0.078 / 0.043 dB, paper 11.0 / 6.2 / 5.6 dB on x_a[E1-yaw], x_a[E2-pitch], x_a[E2-yaw] per
    i_c[E1-pitch].  With quasi-static (undamped) static modes in both, the loaded condensation misses
    by 0.41 / 0.069 / 0.13 dB and the paper's by 9.9 / 6.2 / 5.1 dB: in a damped structure the loaded
    condensation needs the static modes' damping too to reach 0.1 dB.  (Undamped, without the default
    damping and gimbal springs: loaded 0.025 / 0.080 / 0.044 dB, paper 5.6 / 4.2 / 23.1 dB.)"""
    from verification.compare import response_differences
    from verification.suite.closed_loop import response_pairs

    hw, st, md, beta = hotfire_quick
    assert beta is not None and beta > 0
    acts = {a.name: a.params for a in hw.actuators}
    pairs, direct = response_pairs(hw)
    cross = [p for p in pairs if p not in direct and p[1].startswith("x_a[")]
    assert len(cross) == 3
    f = np.geomspace(st.band_hz[0], st.band_hz[1], st.n_freq)
    ins, outs = sorted({p[0] for p in cross}), sorted({p[1] for p in cross})
    worst = {}
    for kv in (beta, None):
        H_full = frequency_response(build_masv(md, acts, None, structural_beta=kv), f, ins, outs)
        for c in ("loaded", "paper"):
            H = frequency_response(build_masv(md, acts, st.cutoff_hz, condensation=c, structural_beta=kv), f, ins, outs)
            worst[c, kv is not None] = [response_differences(H_full[:, outs.index(o), ins.index(i)],
                                                             H[:, outs.index(o), ins.index(i)], 40.0)[0] for i, o in cross]
    assert max(worst["loaded", True]) < 0.1, worst
    assert min(worst["paper", True]) > 1.0 and min(worst["paper", False]) > 1.0, worst
    assert max(worst["loaded", False]) > 0.1, worst          # quasi-static static modes drop beta omega
