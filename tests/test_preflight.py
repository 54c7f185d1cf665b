"""The preflight (verification.preflight): the embedded cases pass it, the mesh estimate agrees with
real meshes, the limits say what they measured, and suspicious but valid input becomes a warning."""
from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from masv.validation import ValidationError
from verification import preflight
from verification.cases import case_names, case_from_dict, load_case

from tests.toml_text import DELETE, embedded_case_doc, mutate

SINGLE = embedded_case_doc("single-engine")
E0, A0 = ("hardware", "engines", 0), ("hardware", "actuators", 0)


def _case(*muts):
    doc = SINGLE
    for p, v in muts:
        doc = mutate(doc, p, v)
    return case_from_dict(doc)


@pytest.mark.parametrize("name", case_names())
def test_embedded_cases_pass_and_raise_no_warning(name):
    case = load_case(name)
    for quick in (False, True):
        preflight.check_case(case, quick)
        assert preflight.suspicious(case, quick) == []


def test_the_resource_check_uses_the_mesh_estimate_of_fem_models():
    """One estimator (``fem_models.structures.estimate_mesh``, tested against real meshes in
    test_fem_mesh.py): the preflight limit is applied to its DoF count."""
    from fem_models.structures import estimate_mesh
    assert preflight.estimate_mesh is estimate_mesh


def test_a_tiny_mesh_is_refused_with_the_estimate_in_the_message():
    case = _case((("analysis", "maxh"), 0.01))
    with pytest.raises(ValidationError) as e:
        preflight.check_case(case, False)
    assert e.value.field == "[analysis].maxh"
    assert "degrees of freedom" in e.value.message and "GB" in e.value.message
    # the largest accepted mesh is the one at the limit
    ok = _case((("analysis", "maxh"), 0.05))
    preflight.check_case(ok, False)
    assert preflight.estimate_mesh(ok.hardware, 0.05).n_dofs < preflight.MAX_FE_DOFS


def test_time_steps_are_counted_against_the_limit():
    d = 0.4
    at_limit = d / preflight.MAX_TIME_STEPS
    preflight.check_case(_case((("analysis", "step_duration"), d), (("analysis", "step_h"), at_limit * 1.01)), False)
    with pytest.raises(ValidationError, match="step_h"):
        preflight.check_case(_case((("analysis", "step_duration"), d), (("analysis", "step_h"), at_limit / 1.01)), False)


def test_quick_overrides_are_named_as_quick():
    case = _case((("quick", "step_h"), 0.3))            # above the quick step_duration 0.25 s, below 0.4 s
    preflight.check_case(case, False)
    with pytest.raises(ValidationError) as e:
        preflight.check_case(case, True)
    assert e.value.field == "[quick].step_h" and "[quick].step_duration" in e.value.message


def _warnings(case):
    fs = preflight.suspicious(case)
    assert all(f.severity == "warning" for f in fs)
    return " | ".join(f.text for f in fs)


def test_thrust_pointing_away_from_the_structure_is_a_warning():
    # the structure (attach points at z = +0.45 m) lies along +z of the gimbal: thrust along -z is suspicious
    w = _warnings(_case((E0 + ("thrust_direction",), [0.0, 0.0, -1.0]), (E0 + ("thrust",), 1.0e6)))
    assert "engines[E1]" in w and "away from the structure" in w
    # an engine given by mass properties with its cg above the gimbal, thrust still +z
    mp = {"mass": 3412.0, "cg": [0.0, 0.0, 1.5], "inertia_cg": [[3000.0, 0, 0], [0, 3000.0, 0], [0, 0, 2000.0]]}
    w = _warnings(_case((E0 + ("nozzle",), DELETE), (E0 + ("mass_properties",), mp)))
    assert "centre of mass" in w
    # the same engine hanging below its gimbal: nothing to say
    mp["cg"] = [0.0, 0.0, -1.5]
    assert _warnings(_case((E0 + ("nozzle",), DELETE), (E0 + ("mass_properties",), mp))) == ""


def test_light_engine_overdamped_valve_and_far_attach_point_are_warnings():
    mp = {"mass": 0.5, "cg": [0.0, 0.0, -1.0], "inertia_cg": [[0.2, 0, 0], [0, 0.2, 0], [0, 0, 0.1]]}
    assert "0.5 kg" in _warnings(_case((E0 + ("nozzle",), DELETE), (E0 + ("mass_properties",), mp)))
    assert "zeta_v = 1.2" in _warnings(_case((A0 + ("overrides",), {"zeta_v": 1.2})))
    w = _warnings(_case((A0 + ("structure_point",), [4.0, 0.0, 0.45])))
    assert "actuators[E1-pitch].structure_point" in w and "from the gimbal" in w


def test_attach_point_outside_a_given_mesh_is_a_warning():
    case = _case()

    @dataclasses.dataclass
    class Mesh:
        nodes: np.ndarray

    inside = Mesh(np.array([[-1.0, -1.0, -0.1], [1.0, 1.0, 1.1]]))
    assert preflight.suspicious(case, mesh=inside) == []
    small = Mesh(np.array([[-0.2, -0.2, 0.0], [0.2, 0.2, 1.0]]))
    fs = preflight.suspicious(case, mesh=small)
    assert {f.text.split(".structure_point")[0] for f in fs} == {"hardware.actuators[E1-pitch]", "hardware.actuators[E1-yaw]"}
    assert "0.55 m outside" in fs[0].text


def test_a_nozzle_engine_lighter_than_1_kg_is_a_warning():
    light = {"powerhead_mass": 0.0, "density": 1.0, "wall_thickness": 0.001, "sections": 64}
    w = _warnings(_case((E0 + ("nozzle",), light)))
    assert "engines[E1]: mass" in w and "below 1 kg" in w


@pytest.mark.parametrize("zeta", [-0.1, -0.0, 0.0, 0.005, 0.999, 1.0, 2.0, float("nan"), float("inf")])
def test_zeta_follows_one_rule_in_the_toml_and_on_the_command_line(zeta, capsys):
    from verification import cli
    try:
        _case((("analysis", "damping"), {"model": "modal", "zeta": zeta}))   # the ratio of SPEC 4.4's table
        toml_ok = True
    except ValidationError as e:
        assert e.field == "[analysis].damping.zeta"
        toml_ok = False
    code = cli.main(["margins", "--case", "rs25-simplex", "--zeta", repr(zeta), "--json"])
    assert (code == 0) == toml_ok and code in (0, 2)
    assert toml_ok == (0 <= zeta < 1)
