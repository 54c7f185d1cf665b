"""Rigid-body mass properties of an engine (frozen, validated) and their combination.

The lowest module of :mod:`fem_models.hardware`: the nozzle geometry (:mod:`.nozzle`) produces
:class:`MassProperties`, the engine description (:mod:`.description`) holds them.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from masv.validation import ValidationError, as_array, positive

#: Relative tolerance of the symmetry and triangle-inequality checks of an inertia tensor.
INERTIA_RTOL = 1e-9


@dataclass(frozen=True)
class MassProperties:
    """Rigid-body mass properties: ``mass`` (kg), ``cg`` relative to the gimbal in global axes (m),
    ``inertia_cg`` (3x3, kg m^2) about the centre of mass in global axes.

    A physical inertia is symmetric with positive principal values obeying the triangle inequality
    ``I_1 + I_2 >= I_3`` (both to ``INERTIA_RTOL`` relative to the largest principal value)."""

    mass: float
    cg: np.ndarray
    inertia_cg: np.ndarray

    def __post_init__(self):
        object.__setattr__(self, "mass", positive("mass_properties.mass", self.mass))
        object.__setattr__(self, "cg", as_array("mass_properties.cg", self.cg, (3,)))
        I = as_array("mass_properties.inertia_cg", self.inertia_cg, (3, 3))
        if np.max(np.abs(I - I.T)) > INERTIA_RTOL * np.max(np.abs(I)):
            raise ValidationError("mass_properties.inertia_cg", "expected a symmetric matrix")
        ev = np.linalg.eigvalsh(I)
        if ev.min() <= 0 or ev.sum() - 2 * ev.max() < -INERTIA_RTOL * ev.max():
            raise ValidationError("mass_properties.inertia_cg",
                                  f"not a physical inertia (principal values {ev}): need positive values obeying the triangle inequality")
        object.__setattr__(self, "inertia_cg", I)

    def inertia_about(self, point) -> np.ndarray:
        """Inertia (3x3) about ``point`` (relative to the gimbal, m) by the parallel-axis theorem."""
        d = self.cg - np.asarray(point, float)
        return self.inertia_cg + self.mass * (d @ d * np.eye(3) - np.outer(d, d))


def combine(parts) -> tuple[float, np.ndarray, np.ndarray]:
    """Total mass, cg and inertia about the cg of ``(mass, cg, I_cg)`` parts (parallel-axis theorem)."""
    m = sum(p[0] for p in parts)
    cg = sum(p[0] * p[1] for p in parts) / m
    I = np.zeros((3, 3))
    for mi, ci, Ii in parts:
        d = ci - cg
        I += Ii + mi * (d @ d * np.eye(3) - np.outer(d, d))
    return m, cg, I
