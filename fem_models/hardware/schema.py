"""Reading a hardware description from TOML (layout: :mod:`.description`), strictly typed.

Every leaf has one type and no silent coercion: a number is a TOML number (integer or float, not
a boolean, not a string: ``K_ac = "1.2e8"`` is an error), an integer count is a TOML integer, a
name or choice is a string, a point or axis an array of 3 numbers, ``K_n``/``D_n`` and
``inertia_cg`` arrays of 3x3 numbers.  Errors name the full field path with the element's name in
brackets (``hardware.actuators[E1-pitch].overrides.K_ac``, ``hardware.engines[E2].thrust``,
``hardware.structure.params.post_half``); the index is used while the name is not yet known.
Physical and geometric rules (positive values, unit axes, moment arms, PSD matrices) are checked
by the dataclasses of :mod:`.description` when they are built here.
"""
from __future__ import annotations

import dataclasses
from pathlib import Path

from masv.files import read_toml
from masv.params import PRESETS, ActuatorParams, actuator_preset
from masv.validation import (ValidationError, check_keys, toml_array, toml_integer, toml_number, toml_string,
                             within)

from .description import BOUNDARIES, STANDARD_GRAVITY, Actuator, Engine, Hardware, MaterialParams, StructureSpec
from .mass import MassProperties
from .nonlinear import Nonlinear, nonlinear_from_dict
from .nozzle import MAX_SECTIONS, MIN_SECTIONS, NozzleGeometry


def _fields(cls) -> set:
    return {f.name for f in dataclasses.fields(cls) if f.init}


def _numbers(where: str, table: dict, names) -> dict:
    """``table`` with every key of ``names`` present checked as a TOML number."""
    out = dict(table)
    for k in names:
        if k in out:
            out[k] = toml_number(f"{where}.{k}", out[k])
    return out


def _element(where: str, kind: str, i: int, table) -> str:
    """``where.kind[name]`` when the element has a usable name, else ``where.kind[i]``."""
    name = table.get("name") if isinstance(table, dict) else None
    return f"{where}.{kind}[{name if isinstance(name, str) and name else i}]"


def _list(where: str, value) -> list:
    if not isinstance(value, list):
        raise ValidationError(where, "expected an array of tables ([[...]])")
    return value


def nozzle_from_dict(where: str, table) -> NozzleGeometry:
    check_keys(where, table, _fields(NozzleGeometry))
    t = _numbers(where, table, _fields(NozzleGeometry) - {"shape", "sections"})
    if "shape" in t:
        toml_string(f"{where}.shape", t["shape"])
    if "sections" in t:
        toml_integer(f"{where}.sections", t["sections"], minimum=MIN_SECTIONS, maximum=MAX_SECTIONS)
    with within(where.rsplit(".", 1)[0]):
        return NozzleGeometry(**t)


def mass_properties_from_dict(where: str, table) -> MassProperties:
    check_keys(where, table, _fields(MassProperties), _fields(MassProperties))
    t = {"mass": toml_number(f"{where}.mass", table["mass"]),
         "cg": toml_array(f"{where}.cg", table["cg"], (3,)),
         "inertia_cg": toml_array(f"{where}.inertia_cg", table["inertia_cg"], (3, 3))}
    with within(where.rsplit(".", 1)[0]):
        return MassProperties(**t)


def engine_from_dict(where: str, table) -> Engine:
    """One ``[[engines]]`` table; ``where`` is its path (``hardware.engines[E1]``)."""
    check_keys(where, table, _fields(Engine), {"name", "gimbal"})
    e = dict(table)
    e["name"] = toml_string(f"{where}.name", e["name"])
    for k in ("gimbal", "pitch_axis", "yaw_axis", "thrust_direction"):
        if k in e:
            e[k] = toml_array(f"{where}.{k}", e[k], (3,))
    for k in ("K_n", "D_n"):
        if k in e:
            e[k] = toml_array(f"{where}.{k}", e[k], (3, 3))
    if "thrust" in e:
        e["thrust"] = toml_number(f"{where}.thrust", e["thrust"])
    if "nozzle" in e:
        e["nozzle"] = nozzle_from_dict(f"{where}.nozzle", e["nozzle"])
    if "mass_properties" in e:
        e["mass_properties"] = mass_properties_from_dict(f"{where}.mass_properties", e["mass_properties"])
    with within(where.rsplit(".", 1)[0]):
        return Engine(**e)


ACTUATOR_KEYS = {"name", "engine", "structure_point", "engine_point", "preset", "overrides"}


def actuator_from_dict(where: str, table) -> Actuator:
    """One ``[[actuators]]`` table; ``where`` is its path (``hardware.actuators[E1-pitch]``)."""
    check_keys(where, table, ACTUATOR_KEYS, {"name", "engine", "structure_point", "engine_point"})
    name = toml_string(f"{where}.name", table["name"])
    engine = toml_string(f"{where}.engine", table["engine"])
    a = toml_array(f"{where}.structure_point", table["structure_point"], (3,))
    b = toml_array(f"{where}.engine_point", table["engine_point"], (3,))
    preset = toml_string(f"{where}.preset", table.get("preset", "rs25"))
    overrides = table.get("overrides", {})
    check_keys(f"{where}.overrides", overrides, _fields(ActuatorParams))
    overrides = _numbers(f"{where}.overrides", overrides, _fields(ActuatorParams))
    if preset not in PRESETS:
        raise ValidationError(f"{where}.preset", f"unknown actuator preset {preset!r}; known: {sorted(PRESETS)}")
    with within(f"{where}.overrides"):
        params = actuator_preset(preset, **overrides)
    with within(where.rsplit(".", 1)[0]):
        return Actuator(name, engine, a, b, params)


def structure_from_dict(where: str, table, base: Path | None = None) -> StructureSpec:
    """The ``[structure]`` table; ``where`` is its path (``hardware.structure``).

    Either ``generator`` + ``maxh`` (+ ``material``, ``params``), or ``file`` (+ ``patch_model``,
    ``boundary``, ``payload``):
    an imported model, relative to ``base`` (the directory of the file the table is written in;
    default the working directory), which must exist."""
    if isinstance(table, dict) and "file" in table:
        check_keys(where, table, {"file", "patch_model", "boundary", "payload"}, {"file"})
        f = toml_string(f"{where}.file", table["file"])
        p = Path(f) if Path(f).is_absolute() else Path(base or ".") / f
        if not p.is_file():
            raise ValidationError(f"{where}.file", f"no such file {str(p)!r} (an imported model: a masv-femesh '.npz' "
                                                   "written by `masv import`, or an interface description '.toml')")
        pm = toml_string(f"{where}.patch_model", table.get("patch_model", "rigid"))
        extra = {}
        if "boundary" in table:                # free (flight): the imported model's own boundary, checked on import
            extra["boundary"] = toml_string(f"{where}.boundary", table["boundary"], allowed=BOUNDARIES)
        if "payload" in table:
            extra["payload"] = mass_properties_from_dict(f"{where}.payload", table["payload"])
        with within(where.rsplit(".", 1)[0]):
            return StructureSpec(file=str(p.resolve()), patch_model=pm, **extra)
    check_keys(where, table, _fields(StructureSpec) - {"file"}, {"generator", "maxh"})
    s = dict(table)
    s["generator"] = toml_string(f"{where}.generator", s["generator"])
    s["maxh"] = toml_number(f"{where}.maxh", s["maxh"])
    if "patch_model" in s:
        s["patch_model"] = toml_string(f"{where}.patch_model", s["patch_model"])
    if "boundary" in s:
        s["boundary"] = toml_string(f"{where}.boundary", s["boundary"], allowed=BOUNDARIES)
    if "payload" in s:
        s["payload"] = mass_properties_from_dict(f"{where}.payload", s["payload"])
    if "material" in s:
        check_keys(f"{where}.material", s["material"], _fields(MaterialParams))
        with within(where):
            s["material"] = MaterialParams(**_numbers(f"{where}.material", s["material"], _fields(MaterialParams)))
    if "params" in s:
        check_keys(f"{where}.params", s["params"], set(s["params"]) if isinstance(s["params"], dict) else ())  # a table
        s["params"] = _numbers(f"{where}.params", s["params"], s["params"])
    with within(where.rsplit(".", 1)[0]):
        return StructureSpec(**s)


HARDWARE_KEYS = {"name", "description", "gravity", "structure", "engines", "actuators", "nonlinear"}


def hardware_from_dict(data: dict, *, where: str = "hardware", base: Path | None = None) -> Hardware:
    """Build a :class:`Hardware` from the TOML layout of :mod:`.description` (engine mass
    properties resolved here, once); ``base``: the directory relative file names are taken from."""
    check_keys(where, data, HARDWARE_KEYS, {"name", "engines", "actuators"})
    name = toml_string(f"{where}.name", data["name"])
    description = data.get("description", "")
    if not isinstance(description, str):
        raise ValidationError(f"{where}.description", f"expected a string, got {description!r}")
    gravity = toml_array(f"{where}.gravity", data.get("gravity", list(STANDARD_GRAVITY)), (3,))
    # the nonlinear options first: cheap, and a bad one is reported before the nozzles are meshed
    nonlinear = nonlinear_from_dict(f"{where}.nonlinear", data["nonlinear"]) if "nonlinear" in data else Nonlinear()
    engines = tuple(engine_from_dict(_element(where, "engines", i, e), e)
                    for i, e in enumerate(_list(f"{where}.engines", data["engines"])))
    actuators = tuple(actuator_from_dict(_element(where, "actuators", i, a), a)
                      for i, a in enumerate(_list(f"{where}.actuators", data["actuators"])))
    structure = structure_from_dict(f"{where}.structure", data["structure"], base) if "structure" in data else None
    with within(where):
        return Hardware(name=name, engines=engines, actuators=actuators, structure=structure,
                        gravity=gravity, description=description, nonlinear=nonlinear)


def load_hardware(path) -> Hardware:
    """Read a hardware TOML file; errors name the file and the field."""
    path = Path(path)
    data = read_toml(path)
    try:
        return hardware_from_dict(data, base=path.resolve().parent)
    except ValidationError as exc:
        raise exc.in_file(path) from exc
