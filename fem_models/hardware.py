"""Hardware description: engines, actuators, structure and boundary (frozen dataclasses, SI units).

Conventions (SPEC Section 2): global frame z up along the vehicle axis, engines hang below their
gimbals, thrust on the vehicle along ``thrust_direction`` (default +z).  Actuator j runs from its
structure-side attach point ``a`` to its engine-side attach point ``b``; the line of action at null
is ``p = (b - a) / |b - a|``.  Gimbal angles are the rotation of the engine relative to the thrust
structure about ``pitch_axis`` then ``yaw_axis`` (a Cardan joint, roll locked).

The same description drives the FEM (``fem_models``), the Pinocchio kinematics and the Exudyn model
(``multibody``), so the two formulations always describe the same hardware.  TOML layout::

    name = "single-engine"
    gravity = [0.0, 0.0, -9.80665]

    [structure]
    generator = "single_engine"      # a name in fem_models.structures.GENERATORS
    maxh = 0.12                      # m, mesh size
    patch_model = "rigid"            # "rigid" (RBE2 fittings) or "rbe3" (weighted average)
    material = { E = 2.0e11, nu = 0.3, rho = 7850.0 }
    params = { ... }                 # generator-specific section sizes

    [[engines]]
    name = "E1"
    gimbal = [0.0, 0.0, 0.0]
    pitch_axis = [0.0, 1.0, 0.0]
    yaw_axis = [1.0, 0.0, 0.0]
    thrust = 0.0
    nozzle = { ... }                 # NozzleGeometry fields, or
    mass_properties = { mass = ..., cg = [...], inertia_cg = [[...]] }

    [[actuators]]
    name = "E1-pitch"
    engine = "E1"
    structure_point = [...]
    engine_point = [...]
    preset = "rs25"
    overrides = { K_ac = 1.0e8 }     # optional ActuatorParams fields
"""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from masv.files import read_toml
from masv.params import ActuatorParams, actuator_preset
from masv.validation import ValidationError, as_array, finite, non_negative, positive, unique_names, unit_vector

STANDARD_GRAVITY = (0.0, 0.0, -9.80665)


@dataclass(frozen=True)
class MaterialParams:
    """Linear isotropic material: Young's modulus ``E`` (Pa), Poisson's ratio ``nu``, density ``rho`` (kg/m^3)."""

    E: float = 2.0e11
    nu: float = 0.3
    rho: float = 7850.0

    def __post_init__(self):
        object.__setattr__(self, "E", positive("material.E", self.E))
        nu = finite("material.nu", self.nu)
        if not -1.0 < nu < 0.5:
            raise ValidationError("material.nu", f"expected -1 < nu < 0.5, got {nu}")
        object.__setattr__(self, "nu", nu)
        object.__setattr__(self, "rho", positive("material.rho", self.rho))


@dataclass(frozen=True)
class MassProperties:
    """Rigid-body mass properties: ``mass`` (kg), ``cg`` relative to the gimbal in global axes (m),
    ``inertia_cg`` (3x3, kg m^2) about the centre of mass in global axes."""

    mass: float
    cg: np.ndarray
    inertia_cg: np.ndarray

    def __post_init__(self):
        object.__setattr__(self, "mass", positive("mass_properties.mass", self.mass))
        object.__setattr__(self, "cg", as_array("mass_properties.cg", self.cg, (3,)))
        I = as_array("mass_properties.inertia_cg", self.inertia_cg, (3, 3))
        if np.max(np.abs(I - I.T)) > 1e-9 * np.max(np.abs(I)):
            raise ValidationError("mass_properties.inertia_cg", "expected a symmetric matrix")
        ev = np.linalg.eigvalsh(I)
        if ev.min() <= 0 or ev.sum() - 2 * ev.max() < -1e-9 * ev.max():
            raise ValidationError("mass_properties.inertia_cg",
                                  f"not a physical inertia (principal values {ev}): need positive values obeying the triangle inequality")
        object.__setattr__(self, "inertia_cg", I)

    def inertia_about(self, point) -> np.ndarray:
        """Inertia (3x3) about ``point`` (relative to the gimbal, m) by the parallel-axis theorem."""
        d = self.cg - np.asarray(point, float)
        return self.inertia_cg + self.mass * (d @ d * np.eye(3) - np.outer(d, d))


@dataclass(frozen=True)
class NozzleGeometry:
    """Bell (or conical) nozzle shell of revolution plus a lumped powerhead (engine axis downward).

    All lengths in m, measured from the gimbal point along the engine axis ``-z``.

    Parameters
    ----------
    shape : {"bell", "cone"}
        Contour of the nozzle shell between throat and exit.
    throat_offset : float
        Distance from gimbal to the throat plane, where the shell starts.
    length : float
        Axial length of the shell from throat to exit plane.
    throat_radius, exit_radius : float
        Inner radii at throat and exit.
    wall_thickness : float
        Shell wall thickness (a closed thick-wall solid of revolution is meshed).
    density : float
        Shell material density, kg/m^3.
    powerhead_mass : float
        Lumped powerhead (turbopumps, combustion chamber) mass, kg.
    powerhead_offset : float
        Distance from gimbal to the powerhead centre of mass.
    powerhead_radius, powerhead_length : float
        The powerhead is a solid cylinder of this size for its own inertia.
    sections : int
        Number of sections of revolution for the shell mesh (256-1024 keeps the polygon error small).
    bell_initial_angle_deg, bell_exit_angle_deg : float
        Wall angles at the throat and at the exit of the parabolic (Rao) bell contour, deg.

    The defaults give an RS-25-like engine (representative, not flight data): 4.3 m from gimbal to
    exit, 2.3 m exit diameter, 3,412 kg, inertia about a gimbal axis 9.0e3 kg m^2 (SPEC Section 5).
    The shell density 3300 kg/m^3 over 12 mm is a smeared tube-wall nozzle (coolant tubes, jackets,
    stiffener hoops); the powerhead (turbopumps, main combustion chamber, ~2,800 kg) is lumped.
    """

    shape: str = "bell"
    throat_offset: float = 1.2
    length: float = 3.1
    throat_radius: float = 0.14
    exit_radius: float = 1.15
    wall_thickness: float = 0.012
    density: float = 3300.0
    powerhead_mass: float = 2800.0
    powerhead_offset: float = 0.85
    powerhead_radius: float = 0.6
    powerhead_length: float = 1.2
    sections: int = 512
    bell_initial_angle_deg: float = 30.0
    bell_exit_angle_deg: float = 8.0

    def __post_init__(self):
        if self.shape not in ("bell", "cone"):
            raise ValidationError("nozzle.shape", f"expected 'bell' or 'cone', got {self.shape!r}")
        for name in ("length", "throat_radius", "exit_radius", "wall_thickness", "density",
                     "powerhead_radius", "powerhead_length"):
            object.__setattr__(self, name, positive(f"nozzle.{name}", getattr(self, name)))
        for name in ("throat_offset", "powerhead_mass", "powerhead_offset"):
            object.__setattr__(self, name, non_negative(f"nozzle.{name}", getattr(self, name)))
        if self.exit_radius <= self.throat_radius:
            raise ValidationError("nozzle.exit_radius", "expected exit_radius > throat_radius")
        for name in ("bell_initial_angle_deg", "bell_exit_angle_deg"):
            v = positive(f"nozzle.{name}", getattr(self, name))
            if v >= 90.0:
                raise ValidationError(f"nozzle.{name}", f"expected an angle below 90 deg, got {v}")
            object.__setattr__(self, name, v)
        if self.bell_exit_angle_deg >= self.bell_initial_angle_deg:
            raise ValidationError("nozzle.bell_exit_angle_deg", "expected the exit angle below the initial wall angle")
        if not isinstance(self.sections, int) or self.sections < 16:
            raise ValidationError("nozzle.sections", f"expected an integer >= 16, got {self.sections!r}")


@dataclass(frozen=True)
class Engine:
    """One gimballed engine.

    Parameters
    ----------
    name : str
    gimbal : array (3,)
        Gimbal pivot point, m; it is also the centroid of the structure's gimbal patch.
    pitch_axis, yaw_axis : array (3,)
        Unit gimbal axes at null (first and second axis of the Cardan joint), orthogonal.
    thrust : float
        Thrust ``F_T``, N (0 in ambient tests).
    thrust_direction : array (3,)
        Unit direction of the thrust force on the vehicle at null (``u0``).
    nozzle : NozzleGeometry or None
    mass_properties : MassProperties or None
        Exactly one of ``nozzle`` and ``mass_properties`` is given.
    K_n, D_n : array (3, 3)
        Gimbal stiffness (N m/rad) and damping (N m s/rad) on the relative rotation.
    """

    name: str
    gimbal: np.ndarray
    pitch_axis: np.ndarray = field(default_factory=lambda: np.array([0.0, 1.0, 0.0]))
    yaw_axis: np.ndarray = field(default_factory=lambda: np.array([1.0, 0.0, 0.0]))
    thrust: float = 0.0
    thrust_direction: np.ndarray = field(default_factory=lambda: np.array([0.0, 0.0, 1.0]))
    nozzle: NozzleGeometry | None = None
    mass_properties: MassProperties | None = None
    K_n: np.ndarray = field(default_factory=lambda: np.zeros((3, 3)))
    D_n: np.ndarray = field(default_factory=lambda: np.zeros((3, 3)))

    def __post_init__(self):
        if not isinstance(self.name, str) or not self.name:
            raise ValidationError("engines.name", f"expected a non-empty string, got {self.name!r}")
        w = f"engines[{self.name}]"
        object.__setattr__(self, "gimbal", as_array(f"{w}.gimbal", self.gimbal, (3,)))
        a1 = unit_vector(f"{w}.pitch_axis", self.pitch_axis)
        a2 = unit_vector(f"{w}.yaw_axis", self.yaw_axis)
        if abs(a1 @ a2) > 1e-9:
            raise ValidationError(f"{w}.yaw_axis", "expected orthogonal pitch and yaw axes")
        object.__setattr__(self, "pitch_axis", a1)
        object.__setattr__(self, "yaw_axis", a2)
        object.__setattr__(self, "thrust", non_negative(f"{w}.thrust", self.thrust))
        object.__setattr__(self, "thrust_direction", unit_vector(f"{w}.thrust_direction", self.thrust_direction))
        if (self.nozzle is None) == (self.mass_properties is None):
            raise ValidationError(f"{w}", "give exactly one of 'nozzle' and 'mass_properties'")
        object.__setattr__(self, "K_n", as_array(f"{w}.K_n", self.K_n, (3, 3)))
        object.__setattr__(self, "D_n", as_array(f"{w}.D_n", self.D_n, (3, 3)))

    @property
    def axes(self) -> np.ndarray:
        """Gimbal axes as columns (3, 2): pitch, yaw."""
        return np.column_stack([self.pitch_axis, self.yaw_axis])


@dataclass(frozen=True)
class Actuator:
    """One TVC actuator from structure point ``structure_point`` (a) to engine point ``engine_point`` (b)."""

    name: str
    engine: str
    structure_point: np.ndarray
    engine_point: np.ndarray
    params: ActuatorParams

    def __post_init__(self):
        if not isinstance(self.name, str) or not self.name:
            raise ValidationError("actuators.name", f"expected a non-empty string, got {self.name!r}")
        w = f"actuators[{self.name}]"
        a = as_array(f"{w}.structure_point", self.structure_point, (3,))
        b = as_array(f"{w}.engine_point", self.engine_point, (3,))
        if np.linalg.norm(b - a) < 1e-6:
            raise ValidationError(f"{w}.engine_point", "zero-length actuator: engine_point equals structure_point")
        object.__setattr__(self, "structure_point", a)
        object.__setattr__(self, "engine_point", b)
        if not isinstance(self.params, ActuatorParams):
            raise ValidationError(f"{w}.params", "expected ActuatorParams")

    @property
    def length(self) -> float:
        return float(np.linalg.norm(self.engine_point - self.structure_point))

    @property
    def line_of_action(self) -> np.ndarray:
        """``p = (b - a)/|b - a|`` at null."""
        return (self.engine_point - self.structure_point) / self.length


@dataclass(frozen=True)
class StructureSpec:
    """Thrust structure: generator name, mesh size ``maxh`` (m), patch model, material, parameters."""

    generator: str
    maxh: float
    material: MaterialParams = field(default_factory=MaterialParams)
    patch_model: str = "rigid"
    params: dict = field(default_factory=dict)

    def __post_init__(self):
        if not isinstance(self.generator, str) or not self.generator:
            raise ValidationError("structure.generator", f"expected a generator name, got {self.generator!r}")
        object.__setattr__(self, "maxh", positive("structure.maxh", self.maxh))
        if self.patch_model not in ("rigid", "rbe3"):
            raise ValidationError("structure.patch_model", f"expected 'rigid' or 'rbe3', got {self.patch_model!r}")
        if not isinstance(self.params, dict):
            raise ValidationError("structure.params", "expected a table of generator parameters")


@dataclass(frozen=True)
class Hardware:
    """Engines, actuators and the thrust structure of one test configuration."""

    name: str
    engines: tuple
    actuators: tuple
    structure: StructureSpec | None = None
    gravity: np.ndarray = field(default_factory=lambda: np.array(STANDARD_GRAVITY))
    description: str = ""

    def __post_init__(self):
        engines = tuple(self.engines)
        actuators = tuple(self.actuators)
        if not engines:
            raise ValidationError("engines", "expected at least one engine")
        if not actuators:
            raise ValidationError("actuators", "expected at least one actuator")
        names = unique_names("engines.name", [e.name for e in engines])
        unique_names("actuators.name", [a.name for a in actuators])
        for a in actuators:
            if a.engine not in names:
                raise ValidationError(f"actuators[{a.name}].engine", f"unknown engine {a.engine!r}; engines: {list(names)}")
        for e in engines:
            if sum(a.engine == e.name for a in actuators) > 2:
                raise ValidationError(f"engines[{e.name}]", "at most two actuators per engine (two gimbal DoF)")
        object.__setattr__(self, "engines", engines)
        object.__setattr__(self, "actuators", actuators)
        object.__setattr__(self, "gravity", as_array("gravity", self.gravity, (3,)))

    def engine(self, name: str) -> Engine:
        for e in self.engines:
            if e.name == name:
                return e
        raise ValidationError("engine", f"unknown engine {name!r}; engines: {[e.name for e in self.engines]}")

    @property
    def actuator_names(self) -> tuple:
        return tuple(a.name for a in self.actuators)

    @property
    def engine_names(self) -> tuple:
        return tuple(e.name for e in self.engines)


# -- TOML ------------------------------------------------------------------------------------

def _check_keys(where: str, table: dict, allowed: set, required: set = frozenset()) -> None:
    if not isinstance(table, dict):
        raise ValidationError(where, f"expected a table, got {type(table).__name__}")
    unknown = sorted(set(table) - allowed)
    if unknown:
        raise ValidationError(where, f"unknown keys {unknown}; allowed: {sorted(allowed)}")
    missing = sorted(required - set(table))
    if missing:
        raise ValidationError(where, f"missing keys {missing}")


def _fields(cls) -> set:
    return {f.name for f in dataclasses.fields(cls)}


def hardware_from_dict(data: dict, *, where: str = "hardware") -> Hardware:
    """Build a :class:`Hardware` from the TOML layout of this module's docstring."""
    _check_keys(where, data, {"name", "description", "gravity", "structure", "engines", "actuators"},
                {"name", "engines", "actuators"})
    engines = []
    for i, e in enumerate(data["engines"] if isinstance(data["engines"], list) else [None]):
        w = f"{where}.engines[{i}]"
        _check_keys(w, e, _fields(Engine), {"name", "gimbal"})
        e = dict(e)
        if "nozzle" in e:
            _check_keys(f"{w}.nozzle", e["nozzle"], _fields(NozzleGeometry))
            e["nozzle"] = NozzleGeometry(**e["nozzle"])
        if "mass_properties" in e:
            _check_keys(f"{w}.mass_properties", e["mass_properties"], _fields(MassProperties), _fields(MassProperties))
            e["mass_properties"] = MassProperties(**e["mass_properties"])
        engines.append(Engine(**e))
    actuators = []
    for i, a in enumerate(data["actuators"] if isinstance(data["actuators"], list) else [None]):
        w = f"{where}.actuators[{i}]"
        _check_keys(w, a, {"name", "engine", "structure_point", "engine_point", "preset", "overrides"},
                    {"name", "engine", "structure_point", "engine_point"})
        overrides = a.get("overrides", {})
        if not isinstance(overrides, dict):
            raise ValidationError(f"{w}.overrides", "expected a table of ActuatorParams fields")
        params = actuator_preset(a.get("preset", "rs25"), **overrides)
        actuators.append(Actuator(a["name"], a["engine"], a["structure_point"], a["engine_point"], params))
    structure = None
    if "structure" in data:
        s = dict(data["structure"])
        _check_keys(f"{where}.structure", s, _fields(StructureSpec), {"generator", "maxh"})
        if "material" in s:
            _check_keys(f"{where}.structure.material", s["material"], _fields(MaterialParams))
            s["material"] = MaterialParams(**s["material"])
        structure = StructureSpec(**s)
    return Hardware(name=str(data["name"]), engines=tuple(engines), actuators=tuple(actuators),
                    structure=structure, gravity=data.get("gravity", STANDARD_GRAVITY),
                    description=str(data.get("description", "")))


def load_hardware(path) -> Hardware:
    """Read a hardware TOML file; errors name the file and the field."""
    path = Path(path)
    data = read_toml(path)
    try:
        return hardware_from_dict(data)
    except ValidationError as exc:
        raise exc.in_file(path) from exc
    except TypeError as exc:
        raise ValidationError(str(path), f"invalid hardware description ({exc})") from exc


def engine_mass_properties(engine: Engine) -> MassProperties:
    """Mass properties of an engine: given directly, or from its nozzle geometry (trimesh)."""
    if engine.mass_properties is not None:
        return engine.mass_properties
    from .nozzle import nozzle_mass_properties  # trimesh is only needed for geometry
    return nozzle_mass_properties(engine.nozzle, axis=-np.asarray(engine.thrust_direction))

