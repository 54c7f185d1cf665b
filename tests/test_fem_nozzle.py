"""Engine mass properties from the trimesh nozzle against closed forms (polygon error ~1e-4)."""
import math

import numpy as np
import pytest

from fem_models.hardware import NozzleGeometry
from fem_models.hardware.nozzle import nozzle_mass_properties, nozzle_profile, shell_mesh

N = 512
POLY = 1 - math.sin(2 * math.pi / N) / (2 * math.pi / N)  # faceting error of N sections


def test_thick_cylinder_shell_closed_form():
    ri, t, L, rho, z0 = 0.5, 0.05, 2.0, 7800.0, 0.3
    nz = NozzleGeometry(shape="cone", throat_offset=z0, length=L, throat_radius=ri, exit_radius=ri * (1 + 1e-12),
                        wall_thickness=t, density=rho, powerhead_mass=0.0, sections=N)
    mp = nozzle_mass_properties(nz)
    ro = ri + t
    m = rho * math.pi * (ro**2 - ri**2) * L
    Izz = 0.5 * m * (ri**2 + ro**2)
    Ixx = m * ((ri**2 + ro**2) / 4 + L**2 / 12)
    tol = 5 * POLY
    assert mp.mass == pytest.approx(m, rel=tol)
    np.testing.assert_allclose(mp.cg, [0, 0, -(z0 + L / 2)], atol=1e-9)
    assert mp.inertia_cg[2, 2] == pytest.approx(Izz, rel=tol)
    assert mp.inertia_cg[0, 0] == pytest.approx(Ixx, rel=tol)
    assert mp.inertia_cg[1, 1] == pytest.approx(Ixx, rel=tol)


def _gauss_revolution(profile_quad, rho):
    """Mass, axial cg and inertias of a solid of revolution of a quadrilateral meridian profile
    (r, z corners), by tensor Gauss quadrature (independent of trimesh)."""
    x, w = np.polynomial.legendre.leggauss(40)
    P = np.asarray(profile_quad)
    m = mz = Irr = Izz2 = 0.0
    for xi, wi in zip(x, w):
        for eta, wj in zip(x, w):
            N = 0.25 * np.array([(1 - xi) * (1 - eta), (1 + xi) * (1 - eta), (1 + xi) * (1 + eta), (1 - xi) * (1 + eta)])
            dN = 0.25 * np.array([[-(1 - eta), (1 - eta), (1 + eta), -(1 + eta)], [-(1 - xi), -(1 + xi), (1 + xi), (1 - xi)]])
            r, z = N @ P
            J = abs(np.linalg.det(dN @ P))
            dm = rho * 2 * math.pi * r * J * wi * wj
            m += dm
            mz += dm * z
            Irr += dm * r**2
            Izz2 += dm * z**2
    zc = mz / m
    return m, zc, Irr, Irr / 2 + Izz2 - m * zc**2


def test_cone_shell_closed_form():
    nz = NozzleGeometry(shape="cone", throat_offset=1.0, length=2.5, throat_radius=0.2, exit_radius=1.0,
                        wall_thickness=0.03, density=5000.0, powerhead_mass=0.0, sections=N)
    mp = nozzle_mass_properties(nz)
    prof = nozzle_profile(nz)
    # the cone profile is the rectangle inner-throat, inner-exit, outer-exit, outer-throat
    n = (len(prof) - 1) // 2
    quad = [prof[0], prof[n - 1], prof[n], prof[2 * n - 1]]
    m, zc, Izz, Ixx = _gauss_revolution(quad, nz.density)
    tol = 5 * POLY
    assert mp.mass == pytest.approx(m, rel=tol)
    assert mp.cg[2] == pytest.approx(zc, rel=tol)
    assert mp.inertia_cg[2, 2] == pytest.approx(Izz, rel=tol)
    assert mp.inertia_cg[0, 0] == pytest.approx(Ixx, rel=tol)


def test_shell_is_watertight_and_ccw():
    mesh = shell_mesh(NozzleGeometry(sections=64))
    assert mesh.is_watertight and mesh.volume > 0
    prof = nozzle_profile(NozzleGeometry())
    x, y = prof[:, 0], prof[:, 1]
    assert 0.5 * np.sum(x[:-1] * y[1:] - x[1:] * y[:-1]) > 0


def test_default_engine_is_rs25_like():
    nz = NozzleGeometry()
    mp = nozzle_mass_properties(nz)
    assert 3400 <= mp.mass <= 3500
    assert nz.throat_offset + nz.length == pytest.approx(4.3)
    J = mp.inertia_about(np.zeros(3))
    assert J[0, 0] == pytest.approx(9.0e3, rel=0.02) and J[1, 1] == pytest.approx(9.0e3, rel=0.02)
    assert mp.cg[2] < 0  # hangs below the gimbal


def test_axis_rotates_the_body():
    nz = NozzleGeometry(sections=128)
    down = nozzle_mass_properties(nz)
    side = nozzle_mass_properties(nz, axis=(1.0, 0.0, 0.0))
    np.testing.assert_allclose(side.cg, [-down.cg[2], 0, 0], atol=1e-9)
    assert side.inertia_cg[0, 0] == pytest.approx(down.inertia_cg[2, 2], rel=1e-9)
    assert side.inertia_cg[2, 2] == pytest.approx(down.inertia_cg[0, 0], rel=1e-6)


def test_mass_properties_cache_returns_the_computed_values_and_cannot_be_corrupted():
    """The revolved-shell integration is done once per geometry; the cached result is
    the uncached one bit for bit, for equal geometries only."""
    from fem_models.hardware import nozzle as nz

    g = nz.NozzleGeometry(sections=64, length=2.9)
    m0, cg0, I0 = nz._engine_frame_mass_properties_uncached(g)
    nz.nozzle_mass_properties(g)
    again = nz.nozzle_mass_properties(nz.NozzleGeometry(sections=64, length=2.9))     # equal, not the same
    assert again.mass == m0 and np.array_equal(again.cg, cg0) and np.array_equal(again.inertia_cg, I0)
    assert nz.nozzle_mass_properties(nz.NozzleGeometry(sections=64, length=3.0)).mass != m0
