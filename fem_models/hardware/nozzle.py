"""Engine mass properties from geometry: a trimesh nozzle shell of revolution plus a powerhead.

The nozzle is a *closed thick-wall* solid of revolution (the meridian profile is a closed,
counter-clockwise polygon: inner contour from throat to exit, then the outer contour back), so
trimesh's volume integrals are valid (``is_watertight`` is asserted; an open shell gives wrong,
even negative, mass without warning).  The powerhead (turbopumps, main combustion chamber) is a
solid cylinder of the given mass on the engine axis.

Contours (inner radius ``r(s)``, ``s`` the axial distance from the throat plane, ``0 <= s <= L``):

* ``"cone"``: straight line from ``r_t`` to ``r_e``;
* ``"bell"``: Rao's parabolic (thrust-optimised) approximation, a quadratic Bezier curve that
  leaves the throat at the initial wall angle ``theta_n`` and reaches the exit at the exit angle
  ``theta_e`` (``NozzleGeometry.bell_initial_angle_deg``, ``bell_exit_angle_deg``, default 30 and
  8 deg); its control point is the intersection of the two tangent lines (G.V.R. Rao, "Exhaust
  nozzle contour for optimum thrust", Jet Propulsion 28, 1958; the parabolic approximation is the
  one used in preliminary design texts, e.g. Sutton & Biblarz, Rocket Propulsion Elements).

The geometry is the frozen :class:`NozzleGeometry` (validated on construction); the engine
description (:mod:`.description`) resolves its mass properties once, when the engine is built.

The wall has constant thickness measured along the contour normal.  The faceting error of
``n`` sections is ``~ 1 - sin(2 pi/n)/(2 pi/n)`` relative (e.g. 2.5e-5 for n = 512).
"""
from __future__ import annotations

import functools

import math

import numpy as np

from dataclasses import dataclass

from masv.validation import ValidationError, non_negative, positive, unit_vector

from .mass import MassProperties, combine

#: Bounds of ``NozzleGeometry.sections`` (the upper one stops a runaway allocation: the shell
#: mesh has ``~240 * sections`` vertices).
MIN_SECTIONS, MAX_SECTIONS = 16, 4096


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
        Number of sections of revolution for the shell mesh (256-1024 keeps the polygon error small);
        at most ``MAX_SECTIONS`` (4096: ~1e6 vertices, a few seconds and ~100 MB in trimesh).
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
        if (not isinstance(self.sections, int) or isinstance(self.sections, bool)
                or not MIN_SECTIONS <= self.sections <= MAX_SECTIONS):
            raise ValidationError("nozzle.sections", f"expected an integer from {MIN_SECTIONS} to {MAX_SECTIONS} "
                                                     f"(resource bound), got {self.sections!r}")




def nozzle_contour(nozzle: NozzleGeometry, n_points: int = 120) -> np.ndarray:
    """Inner wall contour ``(n_points, 2)`` as ``(s, r)``: axial distance from the throat, radius (m)."""
    L, rt, re = nozzle.length, nozzle.throat_radius, nozzle.exit_radius
    t = np.linspace(0.0, 1.0, n_points)
    if nozzle.shape == "cone":
        return np.column_stack([t * L, rt + t * (re - rt)])
    tn = math.tan(math.radians(nozzle.bell_initial_angle_deg))
    te = math.tan(math.radians(nozzle.bell_exit_angle_deg))
    # tangent lines r = rt + tn s and r = re - te (L - s) meet at the Bezier control point
    if tn <= te:
        raise ValidationError("nozzle.shape", "bell: the initial wall angle must exceed the exit angle")
    s_c = (re - rt - te * L) / (tn - te)
    if not 0.0 < s_c < L:
        raise ValidationError("nozzle.exit_radius",
                              f"bell contour impossible for length {L} m and radii {rt}, {re} m "
                              f"with wall angles {nozzle.bell_initial_angle_deg}/{nozzle.bell_exit_angle_deg} deg; use shape='cone'")
    P0, P1, P2 = np.array([0.0, rt]), np.array([s_c, rt + tn * s_c]), np.array([L, re])
    return ((1 - t) ** 2)[:, None] * P0 + (2 * t * (1 - t))[:, None] * P1 + (t**2)[:, None] * P2


def nozzle_profile(nozzle: NozzleGeometry, n_points: int = 120) -> np.ndarray:
    """Closed counter-clockwise meridian polygon ``(k, 2)`` as ``(radius, z)`` in the engine frame.

    The engine frame has the gimbal at the origin and the engine axis along ``-z``.
    """
    c = nozzle_contour(nozzle, n_points)
    ds = np.gradient(c[:, 0])
    dr = np.gradient(c[:, 1])
    norm = np.hypot(ds, dr)
    # outward normal of the inner wall in the (s, r) plane
    n_s, n_r = -dr / norm, ds / norm
    t = nozzle.wall_thickness
    inner = np.column_stack([c[:, 1], -(nozzle.throat_offset + c[:, 0])])
    outer = np.column_stack([c[:, 1] + t * n_r, -(nozzle.throat_offset + c[:, 0] + t * n_s)])
    poly = np.vstack([inner, outer[::-1], inner[:1]])
    # shoelace area in the (r, z) plane: counter-clockwise means positive
    x, y = poly[:, 0], poly[:, 1]
    area = 0.5 * np.sum(x[:-1] * y[1:] - x[1:] * y[:-1])
    if area < 0:
        poly = poly[::-1]
    return poly


def _rotation_from_minus_z(axis: np.ndarray) -> np.ndarray:
    """Rotation matrix taking ``(0, 0, -1)`` to the unit vector ``axis``."""
    a = np.array([0.0, 0.0, -1.0])
    v = np.cross(a, axis)
    c = float(a @ axis)
    if np.linalg.norm(v) < 1e-12:
        return np.eye(3) if c > 0 else np.diag([1.0, -1.0, -1.0])
    vx = np.array([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]])
    return np.eye(3) + vx + vx @ vx * (1.0 / (1.0 + c))


def shell_mesh(nozzle: NozzleGeometry):
    """The watertight trimesh of the nozzle wall in the engine frame (gimbal origin, axis -z)."""
    import trimesh

    poly = nozzle_profile(nozzle)
    mesh = trimesh.creation.revolve(poly, sections=nozzle.sections)
    mesh.density = nozzle.density   # before the volume check: trimesh's integrals are cached per density
    if not mesh.is_watertight:
        raise ValidationError("nozzle", "the revolved nozzle wall is not watertight")
    if mesh.volume <= 0:
        raise ValidationError("nozzle", "the revolved nozzle wall has non-positive volume (profile orientation)")
    return mesh


def nozzle_mass_properties(nozzle: NozzleGeometry, axis=(0.0, 0.0, -1.0)) -> MassProperties:
    """Mass, cg (relative to the gimbal, global axes) and inertia about the cg of an engine.

    Parameters
    ----------
    nozzle : NozzleGeometry
        Shell of revolution + powerhead (lengths from the gimbal along the engine axis).
    axis : array (3,)
        Unit engine axis in global coordinates (pointing from the gimbal to the nozzle exit).

    Returns
    -------
    MassProperties
        ``mass`` (kg), ``cg`` (m, relative to the gimbal), ``inertia_cg`` (kg m^2, global axes).
    """
    axis = unit_vector("axis", axis)
    m, cg, I = _engine_frame_mass_properties(nozzle)
    R = _rotation_from_minus_z(axis)
    return MassProperties(mass=m, cg=R @ cg, inertia_cg=R @ I @ R.T)


@functools.lru_cache(maxsize=64)
def _engine_frame_mass_properties_cached(nozzle: NozzleGeometry):
    m, cg, I = _engine_frame_mass_properties_uncached(nozzle)
    cg.setflags(write=False)
    I.setflags(write=False)
    return m, cg, I


def _engine_frame_mass_properties(nozzle: NozzleGeometry):
    """Mass, cg and inertia about the cg in the engine frame (axis -z), computed once per geometry
    in a process (``NozzleGeometry`` is a frozen dataclass of numbers: equal geometries are equal
    keys).  The revolved shell costs ~0.6 s per engine at 512 sections, and every case load resolves
    every engine (2.5 s of each core-stage load)."""
    m, cg, I = _engine_frame_mass_properties_cached(nozzle)
    return m, np.array(cg), np.array(I)


def _engine_frame_mass_properties_uncached(nozzle: NozzleGeometry):
    import trimesh

    shell = shell_mesh(nozzle)
    mp = shell.mass_properties
    parts = [(float(mp.mass), np.asarray(mp.center_mass, float), np.asarray(mp.inertia, float))]
    if nozzle.powerhead_mass > 0:
        cyl = trimesh.creation.cylinder(radius=nozzle.powerhead_radius, height=nozzle.powerhead_length,
                                        sections=nozzle.sections)
        if not cyl.is_watertight:
            raise ValidationError("nozzle.powerhead", "powerhead cylinder mesh is not watertight")
        cyl.density = nozzle.powerhead_mass / cyl.volume
        cmp = cyl.mass_properties
        parts.append((nozzle.powerhead_mass, np.array([0.0, 0.0, -nozzle.powerhead_offset]),
                      np.asarray(cmp.inertia, float)))
    m, cg, I = combine(parts)
    return float(m), np.asarray(cg, float), np.asarray(I, float)
