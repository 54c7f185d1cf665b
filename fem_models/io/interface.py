"""The interface description of an imported FE model (TOML, validated like the cases).

It says what the FE model file alone cannot: its unit system, which grids (Nastran) or nodes /
node sets (Abaqus) are the test-stand clamp, each engine's structure-side gimbal patch and each
actuator's structure-side attachment patch, with their weights, and how the engines are represented.
Layout (paths relative to the interface file)::

    format = "nastran"                # or "abaqus"
    units = "in-lbf-s"                # required: see fem_models.io.units.UNIT_SYSTEMS
    boundary = "clamped"              # optional: "clamped" (test stand, [clamp]) or "free"
                                      #   (flight, [vehicle_interface] instead of [clamp])

    [model]                           # nastran
    bulk = "vehicle.bdf"              # solid route: GRID (+ CORD2R), CTETRA (4 or 10 nodes), MAT1;
                                      # matrix route (any other deck, fem_models.io.matrix_route):
                                      # GRID, SPOINT, CORD1/2 R/C/S, RBE2, SPC1/SPC, drawn elements
    matrices = "vehicle.op4"          # OP4 with the mass and stiffness matrices (matrix route: the
                                      # g-set KGG/MGG, or a bulk file with DMIG cards)
    mass = "MGG"                      # their names in the OP4 (defaults MGG, KGG)
    stiffness = "KGG"
    # modes = "vehicle.op2"           # optional: SOL 103 eigenvalues/vectors (modal route):
    #                                 #   OP2 (OUGV1) or OP4 with PHG + LAMA (fem_models.io.modal)
    # modes_dofmap = "modes.csv"      # the PHG rows (as dofmap; needed for OP4 modes)
    # dofmap = "vehicle_uset.op2"     # optional: the matrices' rows (USET or EQEXIN OP2, or a
    # dofmap_set = "a"                #   grid,component CSV; fem_models.io.dofmap); without it the
    #                                 #   rows are the g-set (6 per grid) or 3 per grid, ids ascending
    # component = "craig-bampton"     # optional: the matrices are a Craig-Bampton component (names
    #                                 #   MAA/KAA by default; dofmap required, an OP2's set "a" by
    #                                 #   default): b-set grids (6 DoF each, in their CD frames) and
    #                                 #   q-set SPOINTs; every b-set grid is a patch's grid
    #                                 #   (fem_models.io.cb_mesh)

    [model]                           # abaqus
    input = "vehicle.inp"             # *NODE, *ELEMENT (C3D4/C3D10), *NSET, *ELSET
    mass = "vehicle_MASS2.mtx"        # *MATRIX OUTPUT, FORMAT=COORDINATE exports
    stiffness = "vehicle_STIF2.mtx"

    [material]                        # optional, model units; else MAT1 / *ELASTIC + *DENSITY
    E = 2.9e7
    nu = 0.3
    rho = 7.3e-4

    [engines]
    representation = "rigid"          # engines are rigid bodies from the hardware description
    hardware = "vehicle-hardware.toml"   # optional: patch centroids checked against its points

    [clamp]                           # a patch: grids = [...] or nset = "NAME"
    grids = [101, 102, 103]
    weights = "uniform"               # "uniform", "area" (boundary faces in the set) or a list

    [[gimbal]]
    engine = "E1"
    grids = [201, 202, 203, 204]      # or grid = 900: one grid with its 6 DoF (matrix route), e.g.
                                      #   an RBE2's independent grid; no weights
    weights = [0.25, 0.25, 0.25, 0.25]
    pitch_axis = [0.0, 1.0, 0.0]      # optional: checked against the hardware's axes
    yaw_axis = [1.0, 0.0, 0.0]
    angle_points = [9001, 9002]       # with model.modes: the scalar points of (pitch, yaw)

    [[attach]]
    actuator = "E1-pitch"
    nset = "ATTACH-E1-PITCH"
    weights = "area"

Free (flight, ``boundary = "free"``): nothing is clamped; the ``[vehicle_interface]`` patch (same
keys as ``[clamp]``) is the rigid fitting to the rest of the vehicle, where a case's payload
attaches (``fem_models.system``: 6 master DoF at its centroid), and K must have exactly the 6
rigid-body zero modes (:mod:`fem_models.io.inertia`).  It becomes the mesh's ``clamp`` node set,
the name the embedded free structures use for the same fitting.

The patch names in the produced mesh are ``clamp``, ``gimbal:<engine>``, ``attach:<actuator>``
(those of :mod:`fem_models.mesh`).  Only ``representation = "rigid"`` is supported: for the matrix
route the engines are NOT in the FE model (they are added as rigid bodies by
:func:`fem_models.system.assemble_system`).
"""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from masv.files import read_toml
from masv.validation import ValidationError

from .units import UnitSystem, unit_system

FORMATS = ("nastran", "abaqus")
BOUNDARIES = ("clamped", "free")
MODEL_KEYS = {"nastran": ({"bulk", "matrices"}, {"bulk", "matrices", "mass", "stiffness", "modes", "dofmap",
                                                  "dofmap_set", "modes_dofmap", "modes_dofmap_set", "component"}),
              "abaqus": ({"input", "mass", "stiffness"}, {"input", "mass", "stiffness"})}
WEIGHT_MODES = ("uniform", "area")


@dataclass(frozen=True)
class PatchSpec:
    """One patch of the interface: grid/node ids or a named node set, and its weights.

    ``weights`` is ``"uniform"``, ``"area"`` or a tuple of positive numbers (one per id, in the
    order of ``ids``; normalised to sum 1 on use)."""

    name: str
    ids: tuple = ()
    nset: str = ""
    weights: object = "uniform"
    axes: tuple | None = None        # gimbals: (pitch_axis, yaw_axis) or None
    single: bool = False             # one grid with its 6 DoF (``grid = N``; the matrix route)


@dataclass(frozen=True)
class Interface:
    """A validated interface description (module docstring)."""

    format: str
    units: UnitSystem
    model: dict                      # key -> absolute Path (or matrix name for nastran mass/stiffness)
    patches: tuple                   # PatchSpec, clamp first
    material: dict | None = None     # model units
    hardware: Path | None = None
    representation: str = "rigid"
    source: str = ""
    names: dict = field(default_factory=dict)   # nastran: {"mass": "MGG", "stiffness": "KGG"}
    angle_points: dict = field(default_factory=dict)   # engine -> (pitch, yaw) scalar-point ids (modal route)
    boundary: str = "clamped"        # "clamped" (test stand) or "free" (flight)

    def patch(self, name: str) -> PatchSpec:
        for p in self.patches:
            if p.name == name:
                return p
        raise ValidationError("interface", f"no patch {name!r}; patches: {[p.name for p in self.patches]}")


def _keys(where: str, table, allowed: set, required: set = frozenset()) -> None:
    if not isinstance(table, dict):
        raise ValidationError(where, f"expected a table, got {type(table).__name__}")
    unknown = sorted(set(table) - allowed)
    if unknown:
        raise ValidationError(where, f"unknown keys {unknown}; allowed: {sorted(allowed)}")
    missing = sorted(set(required) - set(table))
    if missing:
        raise ValidationError(where, f"missing keys {missing}")


def _axis(where: str, v) -> np.ndarray:
    try:
        a = np.array(v, dtype=float)
    except (TypeError, ValueError):
        raise ValidationError(where, f"expected a 3-vector, got {v!r}") from None
    if a.shape != (3,) or not np.all(np.isfinite(a)) or abs(np.linalg.norm(a) - 1.0) > 1e-9:
        raise ValidationError(where, f"expected a unit 3-vector, got {v!r}")
    return a


def _patch(where: str, name: str, t: dict, extra: set) -> PatchSpec:
    _keys(where, t, {"grids", "nodes", "nset", "weights", "grid"} | extra)
    given = [k for k in ("grids", "nodes", "nset", "grid") if k in t]
    if len(given) != 1:
        raise ValidationError(where, f"expected exactly one of 'grids', 'nodes', 'nset' or 'grid', got {given or 'none'}")
    ids, nset = (), ""
    if given[0] == "grid":
        g = t["grid"]
        if not isinstance(g, int) or isinstance(g, bool) or g <= 0:
            raise ValidationError(f"{where}.grid", f"expected one positive grid id (a single-grid interface), got {g!r}")
        if "weights" in t:
            raise ValidationError(f"{where}.weights", "a single-grid interface has no weights")
        axes = _axes(where, t)
        return PatchSpec(name, (g,), "", "uniform", axes, single=True)
    if given[0] == "nset":
        nset = t["nset"]
        if not isinstance(nset, str) or not nset:
            raise ValidationError(f"{where}.nset", f"expected a node-set name, got {nset!r}")
    else:
        raw = t[given[0]]
        if (not isinstance(raw, list) or not raw
                or not all(isinstance(i, int) and not isinstance(i, bool) and i > 0 for i in raw)):
            raise ValidationError(f"{where}.{given[0]}", f"expected a non-empty list of positive integer ids, got {raw!r}")
        if len(set(raw)) != len(raw):
            raise ValidationError(f"{where}.{given[0]}", "contains duplicate ids")
        ids = tuple(raw)
    w = t.get("weights", "uniform")
    if isinstance(w, str):
        if w not in WEIGHT_MODES:
            raise ValidationError(f"{where}.weights", f"expected one of {list(WEIGHT_MODES)} or a list of numbers, got {w!r}")
    elif isinstance(w, list):
        if not ids:
            raise ValidationError(f"{where}.weights", "explicit weights need the ids listed ('grids' or 'nodes'), not an 'nset'")
        if len(w) != len(ids) or not all(isinstance(x, (int, float)) and not isinstance(x, bool) and x > 0 and np.isfinite(x) for x in w):
            raise ValidationError(f"{where}.weights", f"expected {len(ids)} positive numbers (one per id), got {len(w)} values")
        w = tuple(float(x) for x in w)
    else:
        raise ValidationError(f"{where}.weights", f"expected 'uniform', 'area' or a list, got {w!r}")
    return PatchSpec(name, ids, nset, w, _axes(where, t))


def _axes(where: str, t: dict):
    if "pitch_axis" not in t and "yaw_axis" not in t:
        return None
    if not ("pitch_axis" in t and "yaw_axis" in t):
        raise ValidationError(where, "give both 'pitch_axis' and 'yaw_axis' or neither")
    a1, a2 = _axis(f"{where}.pitch_axis", t["pitch_axis"]), _axis(f"{where}.yaw_axis", t["yaw_axis"])
    if abs(a1 @ a2) > 1e-9:
        raise ValidationError(f"{where}.yaw_axis", "expected an axis orthogonal to pitch_axis")
    return (tuple(a1), tuple(a2))


def interface_from_dict(data: dict, base: Path = Path("."), source: str = "") -> Interface:
    """Validate an interface table; relative paths are taken from ``base``."""
    _keys("interface", data, {"format", "units", "boundary", "model", "material", "engines", "clamp",
                              "vehicle_interface", "gimbal", "attach"}, {"format", "model", "gimbal", "attach"})
    boundary = data.get("boundary", "clamped")
    if boundary not in BOUNDARIES:
        raise ValidationError("boundary", f"expected one of {list(BOUNDARIES)}, got {boundary!r}")
    fitting = "clamp" if boundary == "clamped" else "vehicle_interface"
    other = "vehicle_interface" if boundary == "clamped" else "clamp"
    if other in data:
        raise ValidationError(other, f"a {boundary} model takes [{fitting}], not [{other}]"
                                     + (": nothing is clamped in flight" if boundary == "free" else
                                        " (that is the flight interface of boundary = \"free\")"))
    if fitting not in data:
        raise ValidationError("interface", f"missing keys ['{fitting}']" + (
            " (the free model's rigid fitting to the rest of the vehicle)" if boundary == "free" else ""))
    fmt = data["format"]
    if fmt not in FORMATS:
        raise ValidationError("format", f"expected one of {list(FORMATS)}, got {fmt!r}")
    units = unit_system(data.get("units"), "units")
    required, allowed = MODEL_KEYS[fmt]
    _keys("model", data["model"], allowed, required)
    model, names = {}, {}
    for k, v in data["model"].items():
        if not isinstance(v, str) or not v:
            raise ValidationError(f"model.{k}", f"expected a string, got {v!r}")
        if fmt == "nastran" and k == "component":
            if v != "craig-bampton":
                raise ValidationError("model.component", f"expected 'craig-bampton' (MAA/KAA over b-set grids and "
                                                         f"q-set scalar points), got {v!r}")
            names[k] = v
            continue
        if fmt == "nastran" and k in ("mass", "stiffness", "dofmap_set", "modes_dofmap_set"):
            names[k] = v.lower()
            names[f"{k}:written"] = v
            continue
        p = Path(v)
        model[k] = p if p.is_absolute() else (Path(base) / p)
    if fmt == "nastran":
        cb = names.get("component") == "craig-bampton"
        if cb and "modes" in model:
            raise ValidationError("model.modes", "a Craig-Bampton component carries its own modes (the q-set): no "
                                                 "model.modes with model.component")
        if cb and "dofmap" not in model:
            raise ValidationError("model.dofmap", "a Craig-Bampton component needs the rows of MAA/KAA: a USET OP2 "
                                                  "or a grid,component CSV (component 0 for the q-set's scalar points)")
        names.setdefault("mass", "maa" if cb else "mgg")
        names.setdefault("stiffness", "kaa" if cb else "kgg")
        if "dofmap_set" in names and "dofmap" not in model:
            raise ValidationError("model.dofmap_set", "names the set of a DoF map: give the map too (model.dofmap)")
        names.setdefault("dofmap_set", "g")
        if "modes" in model and model["modes"].suffix.lower() == ".op4" and "modes_dofmap" not in model:
            raise ValidationError("model.modes_dofmap", "OP4 modes (PHG) carry no row labels: give their DoF map "
                                                        "(USET/EQEXIN OP2 or grid,component CSV)")
        names.setdefault("modes_dofmap_set", "g")
    material = None
    if "material" in data:
        _keys("material", data["material"], {"E", "nu", "rho"}, {"E", "nu", "rho"})
        material = {}
        for k, v in data["material"].items():
            if not isinstance(v, (int, float)) or isinstance(v, bool) or not np.isfinite(v):
                raise ValidationError(f"material.{k}", f"expected a number, got {v!r}")
            material[k] = float(v)
    eng = data.get("engines", {})
    _keys("engines", eng, {"representation", "hardware"})
    rep = eng.get("representation", "rigid")
    if rep != "rigid":
        raise ValidationError("engines.representation",
                              f"expected 'rigid' (engines as rigid bodies from the hardware description; "
                              f"engines modelled inside the FE model are not supported yet), got {rep!r}")
    hardware = None
    if "hardware" in eng:
        if not isinstance(eng["hardware"], str):
            raise ValidationError("engines.hardware", f"expected a path, got {eng['hardware']!r}")
        hardware = Path(eng["hardware"]) if Path(eng["hardware"]).is_absolute() else Path(base) / eng["hardware"]
    patches = [_patch(fitting, "clamp", data[fitting], set())]
    angle_points = {}
    for key, who, extra in (("gimbal", "engine", {"pitch_axis", "yaw_axis"}), ("attach", "actuator", set())):
        tables = data[key]
        if not isinstance(tables, list) or not tables:
            raise ValidationError(key, f"expected an array of tables [[{key}]] (at least one)")
        for i, t in enumerate(tables):
            where = f"{key}[{i}]"
            if not isinstance(t, dict) or not isinstance(t.get(who), str) or not t.get(who):
                raise ValidationError(f"{where}.{who}", f"expected the {who} name")
            if key == "gimbal" and "angle_points" in t:
                ap = t["angle_points"]
                if (not isinstance(ap, list) or len(ap) != 2 or len(set(ap)) != 2
                        or not all(isinstance(x, int) and not isinstance(x, bool) and x > 0 for x in ap)):
                    raise ValidationError(f"{where}.angle_points", f"expected two distinct positive scalar-point ids "
                                                                   f"[pitch, yaw], got {ap!r}")
                angle_points[t[who]] = tuple(ap)
            patches.append(_patch(where, f"{key}:{t[who]}",
                                  {k: v for k, v in t.items() if k not in (who, "angle_points")}, extra))
    if "modes" in model:
        engines = [p.name.split(":", 1)[1] for p in patches if p.name.startswith("gimbal:")]
        for i, e in enumerate(engines):
            if e not in angle_points:
                raise ValidationError(f"gimbal[{i}].angle_points", "the modes (model.modes) hold the gimbal angles as "
                                                                   "scalar points: give their ids [pitch, yaw]")
    seen = set()
    for p in patches:
        if p.name in seen:
            raise ValidationError("interface", f"patch {p.name!r} defined twice")
        seen.add(p.name)
    return Interface(fmt, units, model, tuple(patches), material, hardware, rep, source, names, angle_points, boundary)


def load_interface(path) -> Interface:
    """Read and validate an interface TOML file; errors name the file and the field."""
    path = Path(path)
    data = read_toml(path)
    try:
        return interface_from_dict(data, base=path.resolve().parent, source=str(path))
    except ValidationError as exc:
        raise exc.in_file(path) from exc
