"""Nonlinear elements of the TVC load path (SPEC V12): friction, deadband, bearing, load spring.

Each element is an optional, named part of the hardware description with physical parameters; the
default of every one is *off* (``None``), and with every option off every formulation is exactly
the linear model.  TOML layout (one table for the whole test article, applied to every engine /
actuator)::

    [nonlinear.friction]              # gimbal-bearing friction, per gimbal axis
    coulomb_torque = 2.0e3            # N m, Coulomb level T_c
    velocity_scale = 1.0e-3           # rad/s, tanh regularisation w_s: T = T_c tanh(w / w_s) + c_v w
    viscous = 0.0                     # N m s/rad, c_v

    [nonlinear.deadband]              # mechanical backlash in each actuator's load path
    half_width = 1.0e-4               # m, b: no force while |x_a - x_i| < b

    [nonlinear.bearing]               # gimbal-bearing elasticity (rotational, pitch and yaw)
    stiffness = 5.0e7                 # N m/rad, K_b
    damping = 0.0                     # N m s/rad, D_b
    block_mass = 50.0                 # kg, gimbal block (the actuators' engine-side clevis body)
    block_inertia = 5.0               # kg m^2, about each gimbal axis (isotropic)

    [nonlinear.load_spring]           # hardening (> 0) or softening (< 0) load-path spring
    cubic = 1.0e14                    # N/m^3, k_3: f = K_ac d + k_3 d^3 (d the spring deflection)

Sign of the friction torque: it opposes the relative angular velocity ``w`` of the engine in the
gimbal (pitch and yaw separately).  The regularised law becomes Coulomb's sign law as ``w_s -> 0``;
``velocity_scale`` must be small against the vectoring rates (``2 pi f theta``) for the element to
behave as Coulomb friction (stick is then a steep viscous branch of slope ``T_c / w_s``).  The
tanh law's first harmonic at peak rate ``v`` is 0.98 of Coulomb's for ``w_s / v = 0.2``, 0.88 for
0.5 and 0.64 for 1 (``masv.describing.numerical``).  Cost: with the bearing on, the friction acts on
the light gimbal block, and with a deadband as well each gap closure kicks the block across the
steep branch, so the Newton Jacobian is re-formed about every step (docs/guide/greenrun.md); a larger
``w_s`` is the measured remedy.

Topology with the bearing on: the Cardan joint connects the structure to the *gimbal block* (a
rigid body of ``block_mass`` / ``block_inertia`` at the gimbal point, carrying the actuators'
engine-side attach points); the engine hangs on the block through a rotational spring-damper
``K_b``/``D_b`` about the gimbal axes (translations and roll rigid).  For the engine's load
resonance the bearing is then in series with the actuator: ``1/K = 1/(K_L r^2) + 1/K_b``, and
friction, on the block, acts before the bearing: the engine sees it through the Maxwell element
``c K_b / (K_b + s c)`` (``masv.describing.maxwell``; MASV's block node,
``verification.describing_model.with_block``).
"""
from __future__ import annotations

from dataclasses import dataclass

from masv.validation import ValidationError, check_keys, finite, non_negative, positive, toml_number


@dataclass(frozen=True)
class GimbalFriction:
    """Regularised Coulomb + viscous friction about each gimbal axis (module docstring)."""

    coulomb_torque: float
    velocity_scale: float
    viscous: float = 0.0

    def __post_init__(self):
        object.__setattr__(self, "coulomb_torque", non_negative("nonlinear.friction.coulomb_torque", self.coulomb_torque))
        object.__setattr__(self, "velocity_scale", positive("nonlinear.friction.velocity_scale", self.velocity_scale))
        object.__setattr__(self, "viscous", non_negative("nonlinear.friction.viscous", self.viscous))


@dataclass(frozen=True)
class Deadband:
    """Backlash of total gap ``2 half_width`` in each actuator's load path, m."""

    half_width: float

    def __post_init__(self):
        object.__setattr__(self, "half_width", positive("nonlinear.deadband.half_width", self.half_width))


@dataclass(frozen=True)
class BearingElasticity:
    """Rotational gimbal-bearing spring-damper between the gimbal block and the engine."""

    stiffness: float
    block_mass: float
    block_inertia: float
    damping: float = 0.0

    def __post_init__(self):
        object.__setattr__(self, "stiffness", positive("nonlinear.bearing.stiffness", self.stiffness))
        object.__setattr__(self, "block_mass", positive("nonlinear.bearing.block_mass", self.block_mass))
        object.__setattr__(self, "block_inertia", positive("nonlinear.bearing.block_inertia", self.block_inertia))
        object.__setattr__(self, "damping", non_negative("nonlinear.bearing.damping", self.damping))


@dataclass(frozen=True)
class LoadSpring:
    """Cubic load-path spring ``f = K_ac d + cubic d^3``; ``cubic > 0`` hardening, ``< 0`` softening."""

    cubic: float

    def __post_init__(self):
        object.__setattr__(self, "cubic", finite("nonlinear.load_spring.cubic", self.cubic))


@dataclass(frozen=True)
class Nonlinear:
    """The nonlinear options; every one ``None`` (off) by default."""

    friction: GimbalFriction | None = None
    deadband: Deadband | None = None
    bearing: BearingElasticity | None = None
    load_spring: LoadSpring | None = None

    def __post_init__(self):
        for name, cls in _ELEMENTS.items():
            v = getattr(self, name)
            if v is not None and not isinstance(v, cls):
                raise ValidationError(f"nonlinear.{name}", f"expected {cls.__name__} or None")

    @property
    def off(self) -> bool:
        """True when every option is off: the model is exactly the linear one."""
        return all(getattr(self, n) is None for n in _ELEMENTS)


_ELEMENTS = {"friction": GimbalFriction, "deadband": Deadband, "bearing": BearingElasticity,
             "load_spring": LoadSpring}
_REQUIRED = {"friction": {"coulomb_torque", "velocity_scale"}, "deadband": {"half_width"},
             "bearing": {"stiffness", "block_mass", "block_inertia"}, "load_spring": {"cubic"}}
_ALLOWED = {"friction": {"coulomb_torque", "velocity_scale", "viscous"}, "deadband": {"half_width"},
            "bearing": {"stiffness", "damping", "block_mass", "block_inertia"}, "load_spring": {"cubic"}}


def nonlinear_from_dict(where: str, table) -> Nonlinear:
    """The ``[nonlinear]`` table (strict TOML numbers; errors name ``where.element.field``)."""
    check_keys(where, table, set(_ELEMENTS))
    out = {}
    for name, cls in _ELEMENTS.items():
        if name not in table:
            continue
        sub = table[name]
        check_keys(f"{where}.{name}", sub, _ALLOWED[name], _REQUIRED[name])
        vals = {k: toml_number(f"{where}.{name}.{k}", v) for k, v in sub.items()}
        try:
            out[name] = cls(**vals)
        except ValidationError as exc:
            raise ValidationError(f"{where}.{name}.{exc.field.rsplit('.', 1)[-1]}", exc.message) from exc
    return Nonlinear(**out)
