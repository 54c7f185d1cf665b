"""The closed-form checks of ``tests/test_multibody_exudyn.py`` on the linear structure body.

The same test functions (paper Eqs. 9, 10, 21; SPEC 4.2 gravity stiffness; V5 geometry; the
hydraulic Jacobians; V9-style steps and the sine gain) run here with the module's ``model``
fixture and ``_build`` helper switched to ``structure_body="linear"``: they must hold for either
body (multibody.linear_body).
"""
from __future__ import annotations

import functools

import pytest

import multibody.exudyn_model as em
import tests.test_multibody_exudyn as base
from fem_models.configs import load_config
from fem_models.structures import build_structure
from multibody.linearize import linearized_parts
from tests.test_multibody_exudyn import (  # noqa: F401  (collected here with this module's fixtures)
    test_linearised_actuator_blocks_match_physical_equations,
    test_marker_points_equal_hardware,
    test_metadata_records_the_cb_modes_built,
    test_small_step_nonlinear_matches_linearisation,
)

LINEAR = functools.partial(em.build_exudyn_model, structure_body="linear")


@pytest.fixture(autouse=True)
def _linear_body_everywhere(monkeypatch):
    """``_build`` of the base module builds the linear body (it looks ``build_exudyn_model`` up in
    its module globals)."""
    monkeypatch.setattr(base, "build_exudyn_model", LINEAR)


@pytest.fixture(scope="module")
def hw():
    return load_config("single-engine")


@pytest.fixture(scope="module")
def model(hw):
    m = LINEAR(build_structure(hw), hw, n_modes=base.N_MODES)
    assert m.metadata["structure_body"] == "linear"
    return m


@pytest.fixture(scope="module")
def parts(model):
    return linearized_parts(model)


def test_the_base_module_builds_the_linear_body_here():
    """The switch is in effect (a test of this module's own plumbing)."""
    assert base.build_exudyn_model is LINEAR


# the ones that build further structures (3-7 s each): slow here, they run by default in the base module

@pytest.mark.slow
def test_hanging_engine_gravity_stiffness_and_thrust_linear(hw):
    base.test_hanging_engine_gravity_stiffness_and_thrust(hw)


@pytest.mark.slow
def test_pendulum_and_load_resonance_match_simplex_closed_forms_linear(hw, model, parts):
    base.test_pendulum_and_load_resonance_match_simplex_closed_forms(hw, model, parts)


@pytest.mark.slow
def test_closed_loop_eigenvalues_approach_simplex_on_stiff_structure_linear(hw):
    base.test_closed_loop_eigenvalues_approach_simplex_on_stiff_structure(hw)


@pytest.mark.slow
def test_sine_steady_state_amplitude_is_the_linearised_gain_linear(model, hw):
    base.test_sine_steady_state_amplitude_is_the_linearised_gain(model, hw)
