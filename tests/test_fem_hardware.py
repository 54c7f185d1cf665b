"""The hardware description: parsed values equal the TOML, strict types, full field paths,
load-time geometric feasibility, generator names, case references, file errors."""
import copy
import math
import tomllib

import numpy as np
import pytest

from fem_models.configs import config_names, config_path, load_config
from fem_models.hardware import (ARM_RATIO_MIN, AXIS_SINE_MIN, Engine, NozzleGeometry, engine_mass_properties,
                                 hardware_from_dict)
from fem_models.hardware.nozzle import MAX_SECTIONS
from masv.files import read_toml
from masv.params import actuator_preset
from masv.validation import ValidationError
from verification.cases import case_from_dict, load_case


def raw(name):
    with open(config_path(name), "rb") as f:
        return tomllib.load(f)


def mp_engine(**kw):
    """A light engine given by mass properties (no trimesh), keyword overrides of the TOML table."""
    e = {"name": "E1", "gimbal": [0.0, 0.0, 0.0],
         "mass_properties": {"mass": 3000.0, "cg": [0.0, 0.0, -1.2],
                             "inertia_cg": [[4000.0, 0.0, 0.0], [0.0, 4000.0, 0.0], [0.0, 0.0, 1000.0]]}}
    e.update(kw)
    return e


def hw_dict(engine=None, actuators=None, **top):
    d = {"name": "t", "engines": [engine or mp_engine()],
         "actuators": actuators if actuators is not None else [
             {"name": "E1-pitch", "engine": "E1", "structure_point": [0.75, 0.0, 0.45], "engine_point": [0.75, 0.0, -0.55]},
             {"name": "E1-yaw", "engine": "E1", "structure_point": [0.0, 0.75, 0.45], "engine_point": [0.0, 0.75, -0.55]}]}
    d.update(top)
    return d


def error_field(data, where="hardware"):
    with pytest.raises(ValidationError) as exc:
        hardware_from_dict(data, where=where)
    return exc.value.field, exc.value.message


# -- the shipped hardware equals the numbers written in its TOML ------------------------------

@pytest.mark.parametrize("name", ["single-engine", "core-stage-ambient", "core-stage-hotfire"])
def test_parsed_hardware_equals_the_toml_values(name):
    t = raw(name)
    hw = load_config(name)
    assert hw.name == t["name"] and hw.description == t["description"]
    assert hw.gravity.tolist() == t["gravity"]
    s = t["structure"]
    assert (hw.structure.generator, hw.structure.maxh, hw.structure.patch_model) == (s["generator"], s["maxh"], s["patch_model"])
    assert (hw.structure.material.E, hw.structure.material.nu, hw.structure.material.rho) == \
        (s["material"]["E"], s["material"]["nu"], s["material"]["rho"])
    assert hw.structure.params == s["params"]
    assert [e.name for e in hw.engines] == [e["name"] for e in t["engines"]]
    for e, te in zip(hw.engines, t["engines"]):
        assert e.gimbal.tolist() == te["gimbal"]
        assert e.pitch_axis.tolist() == te["pitch_axis"] and e.yaw_axis.tolist() == te["yaw_axis"]
        assert e.thrust == te["thrust"] and e.thrust_direction.tolist() == te["thrust_direction"]
        assert e.nozzle == NozzleGeometry(**te["nozzle"])
        assert e.K_n.tolist() == te["K_n"] and e.D_n.tolist() == te["D_n"]      # representative values
    rs25 = actuator_preset("rs25")
    for a, ta in zip(hw.actuators, t["actuators"]):
        assert (a.name, a.engine) == (ta["name"], ta["engine"])
        assert a.structure_point.tolist() == ta["structure_point"] and a.engine_point.tolist() == ta["engine_point"]
        assert a.params == rs25


def test_engine_mass_properties_are_resolved_once_at_load():
    hw = load_config("single-engine")
    e = hw.engines[0]
    # RS-25-like defaults of NozzleGeometry: 3,412 kg (SPEC 5: ~3,400-3,500 kg), J_n ~ 9.0e3 kg m^2
    assert e.mass.mass == pytest.approx(3412.0, rel=1e-3)
    J = e.mass.inertia_about(np.zeros(3))
    assert e.pitch_axis @ J @ e.pitch_axis == pytest.approx(9.0e3, rel=0.01)
    assert engine_mass_properties(e) is e.mass          # the accessor returns the stored field


@pytest.mark.slow
def test_cases_reference_the_shipped_hardware_once():
    for name in ("single-engine", "core-stage-ambient", "core-stage-hotfire"):
        text = raw(name)
        with open(load_case(name).source, "rb") as f:
            case = tomllib.load(f)
        assert case["hardware"] == name                  # a reference, not a copy
        assert load_case(name).hardware.actuator_names == tuple(a["name"] for a in text["actuators"])
    assert set(config_names()) >= {"single-engine", "core-stage-ambient", "core-stage-hotfire"}


def test_case_hardware_by_file_and_embedded_table_agree(tmp_path):
    base = {"name": "x", "kind": "fem"}
    by_name = case_from_dict({**base, "hardware": "single-engine"})
    (tmp_path / "hw.toml").write_bytes(config_path("single-engine").read_bytes())
    by_file = case_from_dict({**base, "hardware": {"file": "hw.toml"}}, source=str(tmp_path / "case.toml"))
    embedded = case_from_dict({**base, "hardware": raw("single-engine")})
    for c in (by_file, embedded):
        assert c.hardware.actuator_names == by_name.hardware.actuator_names
        assert c.hardware.engines[0].mass.mass == by_name.hardware.engines[0].mass.mass
        assert np.array_equal(c.hardware.actuators[0].engine_point, by_name.hardware.actuators[0].engine_point)
    with pytest.raises(ValidationError, match="unknown hardware configuration 'nope'"):
        case_from_dict({**base, "hardware": "nope"})
    with pytest.raises(ValidationError, match="missing.toml"):
        case_from_dict({**base, "hardware": {"file": "missing.toml"}}, source=str(tmp_path / "case.toml"))
    with pytest.raises(ValidationError) as exc:
        case_from_dict({**base, "hardware": 3})
    assert exc.value.field == "hardware"


# -- strict types, full field paths ------------------------------------------------------------

def _with(path_fn, value):
    d = copy.deepcopy(raw("single-engine"))
    path_fn(d, value)
    return d


STRICT = [
    # (mutation, expected field)
    (lambda d, v: d["actuators"][0].setdefault("overrides", {}).update(K_ac=v), "1.2e8",
     "hardware.actuators[E1-pitch].overrides.K_ac"),
    (lambda d, v: d["actuators"][0].setdefault("overrides", {}).update(K_ac=v), True,
     "hardware.actuators[E1-pitch].overrides.K_ac"),
    (lambda d, v: d["engines"][0].update(thrust=v), "0", "hardware.engines[E1].thrust"),
    (lambda d, v: d["engines"][0].update(thrust=v), False, "hardware.engines[E1].thrust"),
    (lambda d, v: d["structure"]["params"].update(post_half=v), "0.15", "hardware.structure.params.post_half"),
    (lambda d, v: d["structure"].update(maxh=v), "0.1", "hardware.structure.maxh"),
    (lambda d, v: d["structure"]["material"].update(E=v), "2e11", "hardware.structure.material.E"),
    (lambda d, v: d["engines"][0]["nozzle"].update(length=v), "3.1", "hardware.engines[E1].nozzle.length"),
    (lambda d, v: d["engines"][0]["nozzle"].update(sections=v), 512.0, "hardware.engines[E1].nozzle.sections"),
    (lambda d, v: d["engines"][0]["nozzle"].update(sections=v), True, "hardware.engines[E1].nozzle.sections"),
    (lambda d, v: d["engines"][0]["nozzle"].update(shape=v), 1, "hardware.engines[E1].nozzle.shape"),
    (lambda d, v: d["engines"][0].update(gimbal=v), ["0", 0.0, 0.0], "hardware.engines[E1].gimbal[0]"),
    (lambda d, v: d["engines"][0].update(gimbal=v), [0.0, 0.0], "hardware.engines[E1].gimbal"),
    (lambda d, v: d["actuators"][1].update(engine_point=v), [0.0, True, 0.0], "hardware.actuators[E1-yaw].engine_point[1]"),
    (lambda d, v: d["actuators"][1].update(preset=v), 7, "hardware.actuators[E1-yaw].preset"),
    (lambda d, v: d["actuators"][1].update(preset=v), "rs-25", "hardware.actuators[E1-yaw].preset"),
    (lambda d, v: d.update(gravity=v), "down", "hardware.gravity"),
    (lambda d, v: d.update(name=v), 5, "hardware.name"),
    (lambda d, v: d["actuators"][0].setdefault("overrides", {}).update(K_ac=v), -1.0,
     "hardware.actuators[E1-pitch].overrides.K_ac"),
    (lambda d, v: d["actuators"][0].setdefault("overrides", {}).update(Kac=v), 1.0,
     "hardware.actuators[E1-pitch].overrides"),
    (lambda d, v: d["engines"][0].update(K_n=v), [[1.0, 0, 0], [0, 1.0, 0], [0, 0, float("nan")]], "hardware.engines[E1].K_n[2][2]"),
]


@pytest.mark.parametrize("mutate,value,field", STRICT)
def test_strict_types_name_the_full_field(mutate, value, field):
    got, message = error_field(_with(mutate, value))
    assert got == field, message


def test_integers_keep_working_as_numbers():
    d = _with(lambda d, v: d["engines"][0].update(thrust=v), 0)
    assert hardware_from_dict(d).engines[0].thrust == 0.0


# -- load-time structure rules -----------------------------------------------------------------

def test_misspelt_generator_and_parameter_are_rejected_at_load():
    f, m = error_field(_with(lambda d, v: d["structure"].update(generator=v), "single-engine"))
    assert f == "hardware.structure.generator" and "single_engine" in m and "core_stage" in m
    f, m = error_field(_with(lambda d, v: d["structure"]["params"].update(post_hlaf=v), 0.15))
    assert f == "hardware.structure.params.post_hlaf" and "post_half" in m


def test_nozzle_sections_are_bounded():
    f, m = error_field(_with(lambda d, v: d["engines"][0]["nozzle"].update(sections=v), 100_000_000))
    assert f == "hardware.engines[E1].nozzle.sections" and str(MAX_SECTIONS) in m


# -- geometric feasibility ---------------------------------------------------------------------

def test_reference_geometry_passes_and_thresholds_are_relative():
    hardware_from_dict(hw_dict())
    # the same hardware scaled by 1e-3 (mm-sized model) is still feasible: thresholds are relative
    e = mp_engine()
    small = hw_dict(actuators=[
        {"name": "E1-pitch", "engine": "E1", "structure_point": [7.5e-4, 0.0, 4.5e-4], "engine_point": [7.5e-4, 0.0, -5.5e-4]},
        {"name": "E1-yaw", "engine": "E1", "structure_point": [0.0, 7.5e-4, 4.5e-4], "engine_point": [0.0, 7.5e-4, -5.5e-4]}],
        engines=[e])
    hardware_from_dict(small)


@pytest.mark.parametrize("actuators,field,words", [
    # zero-length actuator
    ([{"name": "E1-pitch", "engine": "E1", "structure_point": [0.75, 0.0, 0.45], "engine_point": [0.75, 0.0, 0.45]}],
     "hardware.actuators[E1-pitch].engine_point", "zero-length"),
    # line of action through the gimbal (vertical, on the engine axis)
    ([{"name": "E1-pitch", "engine": "E1", "structure_point": [0.0, 0.0, 0.6], "engine_point": [0.0, 0.0, -1.0]}],
     "hardware.actuators[E1-pitch].engine_point", "passes through the gimbal"),
    # oblique actuator whose line of action, extended, runs through the gimbal
    ([{"name": "E1-pitch", "engine": "E1", "structure_point": [1.5, 0.0, -1.1], "engine_point": [0.75, 0.0, -0.55]}],
     "hardware.actuators[E1-pitch].engine_point", "passes through the gimbal"),
    # torque only about the (locked) roll axis: tangential actuator in the gimbal's horizontal plane
    ([{"name": "E1-pitch", "engine": "E1", "structure_point": [0.75, -0.5, 0.0], "engine_point": [0.75, 0.0, 0.0]}],
     "hardware.actuators[E1-pitch].engine_point", "both gimbal axes"),
    # two actuators on the same gimbal axis
    ([{"name": "E1-pitch", "engine": "E1", "structure_point": [0.75, 0.0, 0.45], "engine_point": [0.75, 0.0, -0.55]},
      {"name": "E1-pitch2", "engine": "E1", "structure_point": [-0.75, 0.0, 0.45], "engine_point": [-0.75, 0.0, -0.55]}],
     "hardware.actuators[E1-pitch2].engine_point", "same gimbal axis"),
])
def test_infeasible_actuator_geometry_is_rejected_at_load(actuators, field, words):
    f, m = error_field(hw_dict(actuators=actuators))
    assert f == field and words in m, m


def test_nearly_singular_moment_arms_use_the_stated_threshold():
    # two actuators whose torques differ by an angle just above / below AXIS_SINE_MIN
    def pair(angle):
        c, s = math.cos(angle), math.sin(angle)
        return [{"name": "A", "engine": "E1", "structure_point": [0.75, 0.0, 0.45], "engine_point": [0.75, 0.0, -0.55]},
                {"name": "B", "engine": "E1", "structure_point": [0.75 * c, 0.75 * s, 0.45],
                 "engine_point": [0.75 * c, 0.75 * s, -0.55]}]
    hardware_from_dict(hw_dict(actuators=pair(3 * AXIS_SINE_MIN)))
    f, m = error_field(hw_dict(actuators=pair(0.3 * AXIS_SINE_MIN)))
    assert f == "hardware.actuators[B].engine_point" and "singular" in m
    assert ARM_RATIO_MIN == pytest.approx(1e-3)


@pytest.mark.parametrize("kw,field", [
    (dict(pitch_axis=[0.0, 0.0, 1.0], yaw_axis=[1.0, 0.0, 0.0]), "hardware.engines[E1].pitch_axis"),
    (dict(pitch_axis=[0.0, 1.0, 0.0], yaw_axis=[0.0, 1.0, 0.0]), "hardware.engines[E1].yaw_axis"),
    (dict(K_n=[[1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, 0.0]]), "hardware.engines[E1].K_n"),
    (dict(D_n=[[-1.0, 0.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]]), "hardware.engines[E1].D_n"),
    (dict(D_n=[[1.0, 0.5, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]), "hardware.engines[E1].D_n"),
    (dict(mass_properties={"mass": -1.0, "cg": [0, 0, -1.0], "inertia_cg": [[1.0, 0, 0], [0, 1.0, 0], [0, 0, 1.0]]}),
     "hardware.engines[E1].mass_properties.mass"),
    (dict(mass_properties={"mass": 1.0, "cg": [0, 0, -1.0], "inertia_cg": [[1.0, 0, 0], [0, 1.0, 0], [0, 0, 5.0]]}),
     "hardware.engines[E1].mass_properties.inertia_cg"),
])
def test_engine_axes_matrices_and_mass_are_checked_at_load(kw, field):
    f, m = error_field(hw_dict(engine=mp_engine(**kw)))
    assert f == field, m


def test_engine_dataclass_rejects_roll_axis_directly():
    with pytest.raises(ValidationError, match="engines\\[E1\\].pitch_axis"):
        Engine("E1", [0.0, 0.0, 0.0], pitch_axis=[0.0, 0.0, -1.0], yaw_axis=[1.0, 0.0, 0.0], nozzle=NozzleGeometry())


# -- files -------------------------------------------------------------------------------------

def test_read_toml_accepts_a_bom_and_names_bad_encodings(tmp_path):
    p = tmp_path / "bom.toml"
    p.write_bytes(b"\xef\xbb\xbfname = 'x'\n")
    assert read_toml(p) == {"name": "x"}
    for name, data, words in [("latin1.toml", "name = 'café'\n".encode("latin-1"), "not a UTF-8"),
                              ("utf16.toml", "name = 'x'\n".encode("utf-16"), "UTF-16"),
                              ("binary.toml", bytes(range(256)), "UTF-8"),
                              ("nul.toml", b"name = 'x'\x00\n", "NUL"),
                              ("bad.toml", b"name = \n", "malformed TOML")]:
        q = tmp_path / name
        q.write_bytes(data)
        with pytest.raises(ValidationError) as exc:
            read_toml(q)
        assert exc.value.field == str(q) and words in exc.value.message, exc.value.message
    with pytest.raises(ValidationError, match="cannot read"):
        read_toml(tmp_path / "absent.toml")
