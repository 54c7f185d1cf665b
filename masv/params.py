"""Physical parameters of the hydraulic servoactuator and of the rigid simplex load.

Sign sketch (SPEC Section 2)::

    structure  a o----[ K_ac ]----[ piston ]----o b  engine (rigid, pivots at gimbal G)
                      x_a > 0: extension,  f > 0: pushes a and b apart

All values in SI units: m, kg, s, N, Pa, rad, m^3/s.  The servovalve torque ``u`` is in N m and
the command current ``i_c`` in A.  Only the products ``k_v k_fb``, ``k_v k_d`` and ``k_v k_tm``
enter the dynamics (paper Eqs. 14, 19); the individual factors are kept because they are the
quantities a hardware data sheet gives.
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

from .validation import ValidationError, check_keys, finite, non_negative, positive


@dataclass(frozen=True)
class ActuatorParams:
    """Hydraulic servoactuator of paper Section 2 (Eqs. 3, 4, 12, 14).

    Parameters
    ----------
    A_p : float
        Piston area, m^2 (Eq. 3: ``x_i' = Q / A_p``).
    K_ac : float
        Oil plus actuator body stiffness ``K_o = K_ac``, N/m (Eq. 1, 38).
    k_v : float
        Servovalve flow gain, m^3/s per N m of torque (Eq. 4).
    omega_v : float
        Servovalve natural frequency, rad/s (Eq. 4).
    zeta_v : float
        Servovalve damping ratio (Eq. 4).
    k_fb : float
        Mechanical piston position feedback, N m / m (Eq. 14).
    k_d : float
        Dynamic pressure feedback gain, N m / Pa (Eq. 14).
    tau_d : float
        DPF washout time constant, s (Eq. 12).
    k_tm : float
        Torque motor gain, N m / A (Eq. 14).
    """

    A_p: float
    K_ac: float
    k_v: float
    omega_v: float
    zeta_v: float
    k_fb: float
    k_d: float
    tau_d: float
    k_tm: float

    def __post_init__(self):
        for name in ("A_p", "K_ac", "k_v", "omega_v", "zeta_v", "k_fb", "tau_d"):
            object.__setattr__(self, name, positive(name, getattr(self, name)))
        object.__setattr__(self, "k_d", non_negative("k_d", self.k_d))
        object.__setattr__(self, "k_tm", finite("k_tm", self.k_tm))

    @property
    def position_loop_gain(self) -> float:
        """``k_v k_fb / A_p``, rad/s: the crossover of the ideal position loop."""
        return self.k_v * self.k_fb / self.A_p

    @property
    def dpf_dashpot(self) -> float:
        """``A_p^2 / (k_v k_d)``, N s/m: the series dashpot the DPF emulates (inf without DPF)."""
        return math.inf if self.k_d == 0 else self.A_p**2 / (self.k_v * self.k_d)

    @property
    def dc_gain(self) -> float:
        """Steady-state stroke per unit current ``k_tm / k_fb``, m/A."""
        return self.k_tm / self.k_fb

    def replace(self, **changes) -> "ActuatorParams":
        """A copy with some fields changed (validated again)."""
        return dataclasses.replace(self, **changes)

    @classmethod
    def from_dict(cls, data: dict, *, where: str = "actuator") -> "ActuatorParams":
        """Build from a mapping with exactly the dataclass fields, naming unknown or missing keys."""
        names = {f.name for f in dataclasses.fields(cls)}
        check_keys(where, data, names, names)
        return cls(**data)


@dataclass(frozen=True)
class RigidLoad:
    """Rigid engine on a gimbal with a single load spring (paper Section 2, Eqs. 1-10).

    Parameters
    ----------
    J_n : float
        Engine inertia about the gimbal axis, kg m^2.
    R : float
        Moment arm of the actuator about the gimbal at null, m (Eq. 2).
    K_L : float
        Load spring: backup structure and engine attach compliance, N/m (Eq. 1).
    K_n : float
        Gimbal angular stiffness (gravity, feedlines), N m/rad (Eq. 8). Default 0.
    D_n : float
        Gimbal viscous damping ``C_n = D_n``, N m s/rad (Eq. 8). Default 0.
    """

    J_n: float
    R: float
    K_L: float
    K_n: float = 0.0
    D_n: float = 0.0

    def __post_init__(self):
        for name in ("J_n", "R", "K_L"):
            object.__setattr__(self, name, positive(name, getattr(self, name)))
        object.__setattr__(self, "K_n", finite("K_n", self.K_n))
        object.__setattr__(self, "D_n", non_negative("D_n", self.D_n))

    def replace(self, **changes) -> "RigidLoad":
        return dataclasses.replace(self, **changes)


def total_stiffness(K_L: float, K_ac: float) -> float:
    """Series stiffness ``K_T = (1/K_L + 1/K_ac)^-1``, N/m (paper Eq. 1)."""
    return 1.0 / (1.0 / K_L + 1.0 / K_ac)


# Reference values of SPEC Section 5 (representative, not flight data).
RS25_J_N = 9.0e3          # kg m^2, engine inertia about a gimbal axis
RS25_R = 0.75             # m, moment arm
RS25_A_P = 8.6e-3         # m^2, piston area
RS25_K_AC = 1.2e8         # N/m, oil + actuator body
RS25_K_L = 5.70e7         # N/m, gives f_L = 9.5 Hz with J_n and R
RS25_LOOP_GAIN = 20.0     # rad/s, k_v k_fb / A_p
RS25_OMEGA_V = 2 * math.pi * 80.0
RS25_ZETA_V = 0.7
RS25_TAU_D = 0.3          # s
# Individual factors: a torque-motor scale of 0.05 N m over 0.1 m of stroke, and a DC gain of
# 10 m/A (0.1 m of stroke for a 10 mA command).  Only their products with k_v matter.
RS25_K_FB = 0.5           # N m / m
RS25_DC_GAIN = 10.0       # m / A


def rs25_reference() -> tuple[ActuatorParams, RigidLoad]:
    """The representative RS-25 TVC actuator and rigid load of SPEC Section 5.

    Calibration: ``J_n``, ``R``, ``K_L`` give the load resonance
    ``f_L = sqrt(K_L R^2 / J_n) / 2 pi = 9.50 Hz`` (Eq. 10), the ambient value the paper reports,
    and with ``K_ac`` the pendulum mode ``f_p = 7.82 Hz`` (Eq. 9).  The position loop gain
    ``k_v k_fb / A_p = 20 rad/s`` sets the servo crossover; the servovalve is a 80 Hz, 0.7 damped
    second-order lag.  The DPF dashpot ``A_p^2 / (k_v k_d)`` equals ``K_T / omega_p``, which damps the
    load mode by 0.2-0.4 over load resonances of 6-12 Hz (the tolerable octave of paper Section 5).
    """
    K_T = total_stiffness(RS25_K_L, RS25_K_AC)
    omega_p = math.sqrt(K_T * RS25_R**2 / RS25_J_N)
    k_v = RS25_LOOP_GAIN * RS25_A_P / RS25_K_FB
    k_d = RS25_A_P**2 * omega_p / (k_v * K_T)
    actuator = ActuatorParams(
        A_p=RS25_A_P,
        K_ac=RS25_K_AC,
        k_v=k_v,
        omega_v=RS25_OMEGA_V,
        zeta_v=RS25_ZETA_V,
        k_fb=RS25_K_FB,
        k_d=k_d,
        tau_d=RS25_TAU_D,
        k_tm=RS25_K_FB * RS25_DC_GAIN,
    )
    load = RigidLoad(J_n=RS25_J_N, R=RS25_R, K_L=RS25_K_L)
    return actuator, load


PRESETS = {"rs25": lambda: rs25_reference()[0]}


def actuator_preset(name: str, **overrides) -> ActuatorParams:
    """Actuator parameters of a named preset, with optional field overrides."""
    if name not in PRESETS:
        raise ValidationError("preset", f"unknown actuator preset {name!r}; known: {sorted(PRESETS)}")
    base = PRESETS[name]()
    if overrides:
        check_keys("overrides", overrides, {f.name for f in dataclasses.fields(ActuatorParams)})
        base = base.replace(**overrides)
    return base
