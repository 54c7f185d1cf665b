"""Consistent unit systems of imported FE models and their factors to SI.

A structural FE model is written in a *consistent* unit system: length L, force F and time s
define the mass unit ``F s^2 / L``.  Reading converts to SI (m, kg, N):

    x_SI = f_L x,   M_SI = f_m M,   K_SI = (f_F / f_L) K,   E_SI = (f_F / f_L^2) E,
    rho_SI = (f_m / f_L^3) rho,   Phi_SI = Phi / sqrt(f_m)   (mass-normalised mode shapes),

with ``f_m = f_F / f_L`` (time in s everywhere, so eigenvalues ``omega^2`` in rad^2/s^2 are the same
in every system).  Factors (exact by definition of the inch, foot and pound-force):

=============  =======  ===============  ======================  ==================================
name           f_L (m)  f_F (N)          mass unit               f_m (kg)
=============  =======  ===============  ======================  ==================================
``SI``         1        1                kg                      1
``m-kg-s``     1        1                kg                      1
``mm-N-s``     1e-3     1                tonne (N s^2/mm)        1000
``mm-t-s``     1e-3     1                tonne                   1000
``mm-kg-ms``   1e-3     1e3 (kN)         kg (kN ms^2/mm)         1  (time unit ms: refused, see below)
``in-lbf-s``   0.0254   4.4482216152605  lbf s^2/in              175.126835246476...
``ft-lbf-s``   0.3048   4.4482216152605  slug (lbf s^2/ft)       14.5939029372064...
=============  =======  ===============  ======================  ==================================

Only systems with the time in seconds are supported (the ``mm-kg-ms`` family would change the
eigenvalues as well); asking for one is a clear error listing the supported names.
"""
from __future__ import annotations

from dataclasses import dataclass

from masv.validation import ValidationError

INCH = 0.0254               # m, exact
FOOT = 0.3048               # m, exact
LBF = 4.4482216152605       # N, exact (0.45359237 kg x 9.80665 m/s^2)


@dataclass(frozen=True)
class UnitSystem:
    """A consistent unit system (time in s): length factor ``f_L`` (m) and force factor ``f_F`` (N)."""

    name: str
    f_L: float
    f_F: float
    mass_unit: str

    @property
    def f_m(self) -> float:
        """Mass factor ``f_F / f_L`` (kg per model mass unit)."""
        return self.f_F / self.f_L

    @property
    def f_K(self) -> float:
        """Stiffness factor (N/m per model stiffness unit)."""
        return self.f_F / self.f_L

    @property
    def f_E(self) -> float:
        """Modulus factor (Pa per model stress unit)."""
        return self.f_F / self.f_L ** 2

    @property
    def f_rho(self) -> float:
        """Density factor (kg/m^3 per model density unit)."""
        return self.f_m / self.f_L ** 3

    def describe(self) -> str:
        return (f"{self.name}: length x {self.f_L:.10g} m, force x {self.f_F:.14g} N, "
                f"mass ({self.mass_unit}) x {self.f_m:.15g} kg, stiffness x {self.f_K:.15g} N/m")


UNIT_SYSTEMS = {
    "SI": UnitSystem("SI", 1.0, 1.0, "kg"),
    "m-kg-s": UnitSystem("m-kg-s", 1.0, 1.0, "kg"),
    "mm-N-s": UnitSystem("mm-N-s", 1e-3, 1.0, "tonne (N s^2/mm)"),
    "mm-t-s": UnitSystem("mm-t-s", 1e-3, 1.0, "tonne"),
    "in-lbf-s": UnitSystem("in-lbf-s", INCH, LBF, "lbf s^2/in"),
    "ft-lbf-s": UnitSystem("ft-lbf-s", FOOT, LBF, "slug (lbf s^2/ft)"),
}


def unit_system(name, field: str = "units") -> UnitSystem:
    """The :class:`UnitSystem` called ``name``; a ValidationError lists the supported names."""
    if name is None:
        raise ValidationError(field, f"missing: the model's unit system is required (one of {sorted(UNIT_SYSTEMS)})")
    if not isinstance(name, str) or name not in UNIT_SYSTEMS:
        raise ValidationError(field, f"unknown unit system {name!r}; supported (time in s): {sorted(UNIT_SYSTEMS)}")
    return UNIT_SYSTEMS[name]
