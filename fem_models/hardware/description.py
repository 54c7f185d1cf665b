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
    generator = "single_engine"      # a name in fem_models.hardware.generators.GENERATOR_PARAMETERS
    maxh = 0.12                      # m, mesh size
    patch_model = "rigid"            # "rigid" (RBE2 fittings) or "rbe3" (weighted average)
    boundary = "clamped"             # "clamped" (test stand, default) or "free" (flight, free-free)
    payload = { mass = ..., cg = [...], inertia_cg = [[...]] }   # free only: rest of the vehicle
    material = { E = 2.0e11, nu = 0.3, rho = 7850.0 }
    params = { ... }                 # generator-specific section sizes
    # or, for an imported FE model (`masv import`), instead of generator/maxh/material/params:
    # file = "vehicle.npz"           # masv-femesh file, or "interface.toml" (imported on the fly);
    #                                # relative to the file this table is written in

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

Every leaf is strictly typed (:mod:`.schema`: numbers are TOML numbers, never strings).  Building
the dataclasses checks the physics and the geometry once, at load time: unit and orthogonal gimbal
axes not along the engine axis, PSD ``K_n``/``D_n``, a physical inertia, a known generator with
known parameters, and per engine the actuators' feasibility (:func:`check_actuator_geometry`:
length, moment arm, torque on the gimbal axes, independent axes), with the relative thresholds
``AXIS_SINE_MIN``, ``ARM_RATIO_MIN``, ``LENGTH_RATIO_MIN``.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from masv.params import ActuatorParams
from masv.validation import (ValidationError, as_array, finite, matrix_3x3_psd, non_negative, positive,
                             unique_names, unit_vector, within)

from .generators import GENERATOR_PARAMETERS
from .mass import MassProperties
from .nonlinear import Nonlinear
from .nozzle import NozzleGeometry, nozzle_mass_properties

STANDARD_GRAVITY = (0.0, 0.0, -9.80665)

#: Geometric feasibility thresholds (relative, checked when the hardware is built):
#: a gimbal axis is "along the engine axis", two directions "parallel", when the sine of their
#: angle is below ``AXIS_SINE_MIN``; an actuator "passes through the gimbal" when its moment arm
#: about the gimbal (the torque of a unit force) is below ``ARM_RATIO_MIN`` times the distance of
#: its engine point from the gimbal; its length is "zero" below ``LENGTH_RATIO_MIN`` times that
#: distance; two actuators of an engine "act on one axis" when their unit gimbal-torque vectors
#: ``axes^T (r_b x p)`` span a parallelogram of area below ``AXIS_SINE_MIN``.
AXIS_SINE_MIN = 1e-3
ARM_RATIO_MIN = 1e-3
LENGTH_RATIO_MIN = 1e-6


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
        Gimbal stiffness (N m/rad) and damping (N m s/rad) on the relative rotation: finite,
        symmetric, positive semidefinite (relative tolerance 1e-9 of the largest entry).

    Attributes
    ----------
    mass : MassProperties
        The engine's mass properties, resolved once on construction: ``mass_properties`` when
        given, else those of the trimesh nozzle (:func:`.nozzle.nozzle_mass_properties`, engine
        axis ``-thrust_direction``).  Every formulation (FEM, Pinocchio, Exudyn) reads this field.
        ``dataclasses.replace`` builds a new engine and so resolves it again (~1 s for a
        512-section trimesh nozzle), which keeps it consistent with the replaced fields.

    The gimbal axes must not lie along the engine axis ``-thrust_direction`` (sine of the angle
    below ``AXIS_SINE_MIN``): a rotation about it is the locked roll.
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
    mass: MassProperties = field(init=False, repr=False, compare=False)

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
        for name, ax in (("pitch_axis", a1), ("yaw_axis", a2)):
            if np.linalg.norm(np.cross(ax, self.thrust_direction)) < AXIS_SINE_MIN:
                raise ValidationError(f"{w}.{name}", "the gimbal axis lies along the engine axis (thrust_direction): "
                                                     f"a rotation about it is the locked roll (need sin(angle) >= {AXIS_SINE_MIN})")
        if (self.nozzle is None) == (self.mass_properties is None):
            raise ValidationError(f"{w}", "give exactly one of 'nozzle' and 'mass_properties'")
        object.__setattr__(self, "K_n", matrix_3x3_psd(f"{w}.K_n", self.K_n))
        object.__setattr__(self, "D_n", matrix_3x3_psd(f"{w}.D_n", self.D_n))
        if self.mass_properties is not None:
            if not isinstance(self.mass_properties, MassProperties):
                raise ValidationError(f"{w}.mass_properties", "expected MassProperties")
            mass = self.mass_properties
        else:
            if not isinstance(self.nozzle, NozzleGeometry):
                raise ValidationError(f"{w}.nozzle", "expected NozzleGeometry")
            with within(w):
                mass = nozzle_mass_properties(self.nozzle, axis=-np.asarray(self.thrust_direction))
        object.__setattr__(self, "mass", mass)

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
        if np.linalg.norm(b - a) <= LENGTH_RATIO_MIN * max(np.linalg.norm(a), np.linalg.norm(b)):
            raise ValidationError(f"{w}.engine_point", "zero-length actuator: engine_point equals structure_point "
                                                       f"(length below {LENGTH_RATIO_MIN:g} of the points' distance from the origin)")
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


#: What ``[structure] file`` may name: a masv-femesh file or an interface description.
IMPORTED_SUFFIXES = (".npz", ".toml")
#: Boundary conditions of the structure: the test stand's clamp, or free-free flight.
BOUNDARIES = ("clamped", "free")


@dataclass(frozen=True)
class StructureSpec:
    """Thrust structure: generator name, mesh size ``maxh`` (m), patch model, material, parameters,
    boundary condition; or an imported FE model ``file``.

    ``boundary``: ``"clamped"`` (test stand, the default): the node set ``"clamp"`` is fixed
    (Dirichlet).  ``"free"`` (flight): nothing is fixed; the same node set is the interface to the
    rest of the vehicle, a rigid fitting (RBE2, 6 master DoFs at its centroid) that carries the
    optional ``payload`` (the rest of the vehicle as a rigid lumped mass: ``mass`` kg, ``cg`` m from
    the interface centroid in global axes, ``inertia_cg`` kg m^2 about its centre of mass).  A free
    structure has the vehicle's 6 rigid-body modes besides the gimbal modes (SPEC 6.4).  A free
    structure needs ``patch_model = "rigid"`` (the Exudyn body floats on its RBE2 interface).

    ``generator`` is a name of :data:`.generators.GENERATOR_PARAMETERS` and ``params`` a subset of
    its parameters (positive numbers, m; the generator's defaults fill the rest): a misspelt name
    is rejected here, when the hardware is loaded, not when meshing.

    ``file`` (an absolute path; then no ``generator``, ``maxh``, ``params`` or ``material``: the
    file carries the mesh and its material) names an imported model: a ``masv-femesh`` ``.npz``
    written by ``masv import``, or an interface description ``.toml`` imported on the fly
    (:func:`fem_models.io.assemble.imported_structure`).
    """

    generator: str = ""
    maxh: float | None = None
    material: MaterialParams = field(default_factory=MaterialParams)
    patch_model: str = "rigid"
    params: dict = field(default_factory=dict)
    file: str = ""
    boundary: str = "clamped"
    payload: MassProperties | None = None

    @property
    def imported(self) -> bool:
        """The structure comes from a file (no generator, no mesh size)."""
        return bool(self.file)

    def __post_init__(self):
        if self.boundary not in BOUNDARIES:
            raise ValidationError("structure.boundary", f"expected one of {list(BOUNDARIES)}, got {self.boundary!r}")
        if self.payload is not None:
            if not isinstance(self.payload, MassProperties):
                raise ValidationError("structure.payload", "expected MassProperties")
            if self.boundary != "free":
                raise ValidationError("structure.payload", "a payload (rest of the vehicle) needs boundary = \"free\": "
                                                           "a clamped structure's interface does not move")
        if self.boundary == "free" and self.patch_model != "rigid":
            raise ValidationError("structure.patch_model", "a free structure needs patch_model = \"rigid\" (the Exudyn "
                                                           f"body floats on its RBE2 interface), got {self.patch_model!r}")
        if self.patch_model not in ("rigid", "rbe3"):
            raise ValidationError("structure.patch_model", f"expected 'rigid' or 'rbe3', got {self.patch_model!r}")
        if not isinstance(self.material, MaterialParams):
            raise ValidationError("structure.material", "expected MaterialParams")
        if self.file:
            if not isinstance(self.file, str) or Path(self.file).suffix not in IMPORTED_SUFFIXES:
                raise ValidationError("structure.file", f"expected a masv-femesh '.npz' (from `masv import`) or an "
                                                        f"interface description '.toml', got {self.file!r}")
            if self.generator or self.maxh is not None or self.params:
                raise ValidationError("structure.file", "an imported structure takes no 'generator', 'maxh' or "
                                                        "'params': the file is the mesh")
            return
        if not isinstance(self.generator, str) or self.generator not in GENERATOR_PARAMETERS:
            raise ValidationError("structure.generator", f"unknown generator {self.generator!r}; known: {sorted(GENERATOR_PARAMETERS)}")
        object.__setattr__(self, "maxh", positive("structure.maxh", self.maxh))
        if not isinstance(self.params, dict):
            raise ValidationError("structure.params", "expected a table of generator parameters")
        known = GENERATOR_PARAMETERS[self.generator]
        unknown = sorted(set(self.params) - set(known))
        if unknown:
            raise ValidationError(f"structure.params.{unknown[0]}",
                                  f"unknown {self.generator} parameter(s) {unknown}; known: {sorted(known)}")
        for k, v in self.params.items():
            positive(f"structure.params.{k}", v)

    def generator_params(self) -> dict:
        """The generator's parameters: its defaults updated with ``params`` (m)."""
        return {**GENERATOR_PARAMETERS[self.generator], **self.params}


@dataclass(frozen=True)
class Hardware:
    """Engines, actuators and the thrust structure of one test configuration."""

    name: str
    engines: tuple
    actuators: tuple
    structure: StructureSpec | None = None
    gravity: np.ndarray = field(default_factory=lambda: np.array(STANDARD_GRAVITY))
    description: str = ""
    nonlinear: Nonlinear = field(default_factory=Nonlinear)   # Green Run options, all off by default

    def __post_init__(self):
        if not isinstance(self.nonlinear, Nonlinear):
            raise ValidationError("nonlinear", "expected fem_models.hardware.nonlinear.Nonlinear")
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
            check_actuator_geometry(e, [a for a in actuators if a.engine == e.name])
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
    def boundary(self) -> str:
        """``"clamped"`` (test stand) or ``"free"`` (flight); a hardware without a structure
        description is clamped."""
        return self.structure.boundary if self.structure is not None else "clamped"

    @property
    def payload(self) -> MassProperties | None:
        """The rest of the vehicle on a free structure's interface (None: none)."""
        return self.structure.payload if self.structure is not None else None

    @property
    def engine_names(self) -> tuple:
        return tuple(e.name for e in self.engines)




def gimbal_torque_arm(engine: Engine, actuator: Actuator) -> np.ndarray:
    """Gimbal-axis torque per unit actuator force at null, m: ``axes^T (r_b x p)`` (2,).

    ``r_b = b - G`` is the engine point from the gimbal and ``p`` the line of action; for the
    reference hardware this is ``(+-R, 0)`` with the moment arm ``R`` (paper Eq. 2)."""
    r = actuator.engine_point - engine.gimbal
    return engine.axes.T @ np.cross(r, actuator.line_of_action)


def check_actuator_geometry(engine: Engine, actuators) -> None:
    """Geometric feasibility of the actuators of one engine (thresholds: module constants).

    Rejects, naming the field: a zero-length actuator, a line of action through the gimbal (moment
    arm ~0), an actuator whose torque has no component on either gimbal axis (it only drives the
    locked roll), and two actuators acting on the same gimbal axis (the 2x2 moment-arm matrix is
    singular, so the engine is not controllable in two axes)."""
    arms = []
    for a in actuators:
        w = f"actuators[{a.name}]"
        r = a.engine_point - engine.gimbal
        scale = max(float(np.linalg.norm(r)), float(np.linalg.norm(a.structure_point - engine.gimbal)))
        if a.length <= LENGTH_RATIO_MIN * scale:
            raise ValidationError(f"{w}.engine_point", f"zero-length actuator (length {a.length:.3g} m, below "
                                                       f"{LENGTH_RATIO_MIN:g} of its distance from the gimbal)")
        if np.linalg.norm(r) <= ARM_RATIO_MIN * scale:
            raise ValidationError(f"{w}.engine_point", f"coincides with the gimbal of engine {engine.name}: the actuator "
                                                       f"has no moment arm (|b - G| below {ARM_RATIO_MIN:g} of {scale:.3g} m)")
        arm = float(np.linalg.norm(np.cross(r, a.line_of_action)))
        if arm < ARM_RATIO_MIN * scale:
            raise ValidationError(f"{w}.engine_point", f"zero moment arm about the gimbal of engine {engine.name}: its line "
                                                       f"of action passes through the gimbal (moment arm {arm:.3g} m, below "
                                                       f"{ARM_RATIO_MIN:g} of the attach point's distance {scale:.3g} m)")
        g = gimbal_torque_arm(engine, a)
        if np.linalg.norm(g) < ARM_RATIO_MIN * scale:
            raise ValidationError(f"{w}.engine_point", "the actuator's torque has no component on the pitch or yaw axis "
                                                       f"of {engine.name} (|axes^T (r x p)| = {np.linalg.norm(g):.3g} m): "
                                                       "it is parallel to both gimbal axes' torque directions")
        arms.append((a, g))
    if len(arms) == 2:
        (a1, g1), (a2, g2) = arms
        sine = abs(g1[0] * g2[1] - g1[1] * g2[0]) / (np.linalg.norm(g1) * np.linalg.norm(g2))
        if sine < AXIS_SINE_MIN:
            raise ValidationError(f"actuators[{a2.name}].engine_point",
                                  f"both actuators of {engine.name} ({a1.name}, {a2.name}) act on the same gimbal axis: "
                                  f"the 2x2 moment-arm matrix (stroke Jacobian) is singular (sine of the angle between their torques "
                                  f"{sine:.3g} < {AXIS_SINE_MIN:g})")
