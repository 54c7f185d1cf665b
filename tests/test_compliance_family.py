"""MASV and Exudyn against the full FEM as the backup structure softens (SPEC 4.6).

The single engine's backup structure with Young's modulus scaled from 1 down to 0.01 (its load
stiffness from 0.49 to 0.005 of the actuators' K_ac): the gimbal spring, gravity and thrust act at
the gimbal, and the paper's form applies them in the computed modes only, so its error grows as the
structure softens; with the gimbal ports' residual vectors MASV must reproduce the full FEM's
pendulum (actuators as springs) and load-resonance (actuators rigid) modes at every stiffness, to
the accuracy of the truncated modes' inertia alone.  Exudyn's reference linearisation (SPEC 4.2's
point: the undeformed geometry, the engines' loads carried into the gimbals) must do the same.
"""
from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from fem_models.modes import full_fem_frequencies_hz, mode_count_study, solve_modes
from fem_models.structures import build_structure
from fem_models.system import assemble_system
from masv.analysis import load_resonance_frequencies_hz, pendulum_modes
from verification.cases import load_case
from verification.formulations import build_masv_model
from verification.suite.structure import rigid_actuator_frequencies_hz

SCALES = (1.0, 0.3, 0.1, 0.01)

pytestmark = pytest.mark.slow


def _hardware(scale, *, loads=True, gimbal_spring=True):
    case = load_case("single-engine")
    hw = case.hardware
    mat = dataclasses.replace(hw.structure.material, E=hw.structure.material.E * scale)
    hw = dataclasses.replace(hw, structure=dataclasses.replace(hw.structure, material=mat))
    if not loads:
        hw = dataclasses.replace(hw, gravity=np.zeros(3))
    if not gimbal_spring:
        hw = dataclasses.replace(hw, engines=tuple(dataclasses.replace(e, K_n=np.zeros((3, 3)), D_n=np.zeros((3, 3)))
                                                   for e in hw.engines))
    return case.settings(True), hw


def _member(scale, **kw):
    st, hw = _hardware(scale, **kw)
    mesh = build_structure(hw, maxh=st.maxh)
    system = assemble_system(mesh, hw)
    n = system.n_rigid + st.fem_modes
    w2, V = solve_modes(system, n)
    with_vectors, paper = (mode_count_study(system, w2, V, [n], gimbal_residual=g)[0] for g in (True, False))
    K_ac = np.array([a.params.K_ac for a in hw.actuators])
    n_g = with_vectors.n_gimbal_modes
    ref_p = full_fem_frequencies_hz(system, n_g, actuator_stiffness=K_ac, loads=True)
    ref_l = rigid_actuator_frequencies_hz(system, K_ac, n_g)
    return dict(st=st, hw=hw, mesh=mesh, modal=with_vectors, paper=paper, ref_p=ref_p, ref_l=ref_l)


def _errors(m, modal, cutoff_hz="settings"):
    model = build_masv_model(modal, m["hw"], m["st"], cutoff_hz=cutoff_hz)
    fp = pendulum_modes(model, modal.n_gimbal_modes).frequencies_hz
    fl = load_resonance_frequencies_hz(model)
    return float(np.max(np.abs(fp / m["ref_p"] - 1))), float(np.max(np.abs(fl / m["ref_l"] - 1)))


@pytest.fixture(scope="module")
def family():
    return {s: _member(s) for s in SCALES}


@pytest.mark.parametrize("scale", SCALES)
def test_masv_with_the_gimbal_residual_vectors_matches_the_full_fem(family, scale):
    """At the case's cutoff (250 Hz, 24 modes): measured at most 4.3e-6 (E x 1) and 3.5e-7 (E x 0.01)
    on both mode sets, against V6's tolerance 1e-3; with every mode dynamic only the truncated
    inertia is left."""
    m = family[scale]
    assert max(_errors(m, m["modal"])) < 1e-5
    assert max(_errors(m, m["modal"], cutoff_hz=None)) < 1e-5


def test_the_papers_form_parts_from_the_full_fem_as_the_structure_softens(family):
    """The paper's form (gimbal loads on the computed modes only), largest error of the spring and
    load-resonance modes: measured 2.0e-5, 1.2e-4, 7.3e-4 and 1.2e-2 from E x 1 to E x 0.01; it grows
    as the structure softens.  The vectors take it out: 4.3e-6 at E x 1 (what is left is the
    inertia of the quasi-static modes above f_c), 3.5e-7 or less on the softer structures."""
    paper = [max(_errors(family[s], family[s]["paper"])) for s in SCALES]
    vectors = [max(_errors(family[s], family[s]["modal"])) for s in SCALES]
    assert all(b > 3 * a for a, b in zip(paper, paper[1:]))
    assert paper[-1] > 1e-2
    assert paper[0] > 3 * vectors[0]
    assert all(p > 100 * v for p, v in zip(paper[1:], vectors[1:]))


def test_without_gimbal_loads_the_vectors_change_no_frequency():
    """No gimbal spring, no gravity: nothing acts at the gimbal but the actuators, whose ports carry
    the exact residual already, so the paper's form and the vectors give the same frequencies."""
    m = _member(0.01, loads=False, gimbal_spring=False)
    for a, b in zip(_errors(m, m["modal"]), _errors(m, m["paper"])):
        assert abs(a - b) < 1e-9
    assert max(_errors(m, m["modal"])) < 1e-6


@pytest.mark.parametrize("scale", [1.0, 0.01])
def test_exudyn_reference_linearisation_matches_the_full_fem(family, scale):
    """The gimbal (spring) modes of Exudyn's reference linearisation against the full FEM, gravity
    and gimbal spring on: measured 4e-9 (E x 0.01, 24 Craig-Bampton modes)."""
    from multibody.linearize import linearized_parts, spring_eigenfrequencies_hz
    from verification.formulations import build_exudyn

    m = family[scale]
    ex = build_exudyn(m["mesh"], m["hw"], m["st"])
    fe = spring_eigenfrequencies_hz(ex, m["modal"].n_gimbal_modes, parts=linearized_parts(ex))
    assert np.max(np.abs(fe / m["ref_p"] - 1)) < 1e-6
