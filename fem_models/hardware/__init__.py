"""The hardware description every formulation reads: engines, actuators, thrust structure.

* :mod:`.description`: the frozen dataclasses (:class:`Hardware`, :class:`Engine`,
  :class:`Actuator`, :class:`StructureSpec`, :class:`MaterialParams`) and the geometric
  feasibility rules, with the TOML layout in its docstring;
* :mod:`.schema`: reading that layout from TOML, strictly typed (:func:`hardware_from_dict`,
  :func:`load_hardware`);
* :mod:`.nozzle`: the nozzle geometry (:class:`NozzleGeometry`) and its trimesh mass properties;
* :mod:`.mass`: :class:`MassProperties`;
* :mod:`.generators`: the structure generators' names and parameters.

Imports go one way: mass <- nozzle <- description <- schema (no cycle).  An engine's mass
properties are resolved once, when the :class:`Engine` is built (``Engine.mass``).
"""
from .description import (ARM_RATIO_MIN, AXIS_SINE_MIN, LENGTH_RATIO_MIN, STANDARD_GRAVITY, Actuator, Engine,
                          Hardware, MaterialParams, StructureSpec, check_actuator_geometry, gimbal_torque_arm)
from .generators import GENERATOR_PARAMETERS
from .mass import MassProperties
from .nozzle import NozzleGeometry, nozzle_mass_properties
from .schema import hardware_from_dict, load_hardware


def engine_mass_properties(engine: Engine) -> MassProperties:
    """Mass properties of an engine (``engine.mass``, resolved when the engine was built)."""
    return engine.mass


__all__ = ["ARM_RATIO_MIN", "AXIS_SINE_MIN", "LENGTH_RATIO_MIN", "STANDARD_GRAVITY", "GENERATOR_PARAMETERS",
           "Actuator", "Engine", "Hardware", "MassProperties", "MaterialParams", "NozzleGeometry", "StructureSpec",
           "check_actuator_geometry", "engine_mass_properties", "gimbal_torque_arm", "hardware_from_dict",
           "load_hardware", "nozzle_mass_properties"]
