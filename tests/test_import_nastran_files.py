"""Real Nastran-written files (pyYeti's test data, tests/data/README.md): what the readers give
must equal what Nastran printed in the f06 (inboard.out) and what the bulk data says."""
from pathlib import Path

import numpy as np
import pytest

from fem_models.io.nastran import read_bulk, read_matrices, read_modes, translational_dofs
from masv.validation import ValidationError

DATA = Path(__file__).resolve().parent / "data"
# inboard.out, REAL EIGENVALUES table (tests/data/inboard_eigenvalues.out.txt), as printed
F06_EIGENVALUES = np.array([1.483160e+03, 1.483542e+03, 2.204734e+04])      # (rad/s)^2
F06_CYCLES = np.array([6.129345e+00, 6.130134e+00, 2.363188e+01])           # Hz
F06_GENERALIZED_MASS = 1.0


def test_op2_eigenvalues_equal_the_f06_table():
    pytest.importorskip("pyyeti")
    with pytest.warns(FutureWarning):            # pyyeti announces rdpostop2 -> rdparampost
        modes = read_modes(DATA / "inboard.op2")
    assert modes.lam == pytest.approx(F06_EIGENVALUES, rel=5e-7)     # f06 prints 7 digits
    assert modes.frequencies_hz == pytest.approx(F06_CYCLES, rel=5e-7)
    assert modes.phi.shape == (12, 3)
    assert set(modes.dof[:, 1]) == {1, 2, 3, 4, 5, 6}                # beam grids: 6 components


def test_op4_craig_bampton_matrices_carry_the_f06_modes():
    """KXX/MXX of the inboard superelement: after the 24 b-set DoF (BSET1 123456 on 4 grids in
    inboard.dat) come the fixed-interface modes, with stiffness = eigenvalue and mass = the
    generalized mass 1.0 printed in the f06."""
    M, K = read_matrices(DATA / "inboard.op4", "MXX", "KXX")
    assert M.shape == K.shape == (32, 32)
    q = slice(24, 27)
    assert K.diagonal()[q] == pytest.approx(F06_EIGENVALUES, rel=5e-7)
    assert M.diagonal()[q] == pytest.approx(F06_GENERALIZED_MASS, rel=1e-6)
    Kd = K.toarray()
    assert np.abs(Kd - Kd.T).max() < 1e-6 * np.abs(Kd).max()        # single precision on file
    # and their DoF map is not that of 3-DoF solid grids: refused with the sizes
    with pytest.raises(ValidationError, match="DoF map does not match the matrices: they are 32 x 32.*26 grids"):
        translational_dofs(np.arange(1, 27), M, K)


def test_real_bulk_with_local_displacement_system_is_refused():
    """inboard.blk: GRID 11 has CD = 10 (a CORD2R): refused, naming the grid and the system."""
    with pytest.raises(ValidationError, match=r"GRID 11: displacement coordinate system CD = 10 is not supported"):
        read_bulk(DATA / "inboard.blk")


def test_real_bulk_beam_model_is_refused(tmp_path):
    """The same bulk with CD = 0: its CBAR beams are refused (3-DoF solids only)."""
    text = (DATA / "inboard.blk").read_text().replace(
        "GRID          11       0    600.    300.    300.      10",
        "GRID          11       0    600.    300.    300.       0")
    (tmp_path / "b.blk").write_text(text)
    with pytest.raises(ValidationError, match=r"unsupported element cards \['CBAR'\]"):
        read_bulk(tmp_path / "b.blk")


def test_cord2r_grids_in_basic(tmp_path):
    """CP = CORD2R: a system rotated 90 deg about z and shifted, chained to another CORD2R."""
    (tmp_path / "c.bdf").write_text(
        "BEGIN BULK\n"
        "CORD2R,5,0,1.0,2.0,3.0,1.0,2.0,4.0\n,1.0,3.0,3.0\n"          # origin (1,2,3), x_local = basic y
        "CORD2R,6,5,0.0,0.0,1.0,0.0,0.0,2.0\n,1.0,0.0,1.0\n"          # in 5: origin (0,0,1), axes of 5
        "GRID,1,5,1.0,0.0,0.0\nGRID,2,6,0.0,2.0,0.0\nGRID,3,,7.0,8.0,9.0\n"
        "CTETRA,1,1,1,2,3,3\nENDDATA\n")
    b = read_bulk(tmp_path / "c.bdf")
    # local 5: x -> basic y, y -> basic -x, z -> z
    assert np.allclose(b.xyz, [[1.0, 3.0, 3.0], [-1.0, 2.0, 4.0], [7.0, 8.0, 9.0]], atol=1e-14)


def test_cylindrical_system_is_refused(tmp_path):
    (tmp_path / "c.bdf").write_text("BEGIN BULK\nCORD2C,7,0,0.,0.,0.,0.,0.,1.\n,1.,0.,0.\n"
                                    "GRID,1,7,1.0,0.0,0.0\nENDDATA\n")
    with pytest.raises(ValidationError, match=r"GRID 1: coordinate system 7 is CORD2C \(cylindrical\): not supported"):
        read_bulk(tmp_path / "c.bdf")


def test_op2_modes_of_a_beam_model_are_refused_on_solid_grids():
    """inboard's eigenvectors rotate its (beam) grids: not a 3-DoF solid model."""
    from fem_models.io.nastran import modes_on_grids
    with pytest.warns(FutureWarning):
        modes = read_modes(DATA / "inboard.op2")
    with pytest.raises(ValidationError, match=r"model.modes: the eigenvectors rotate grid \d+"):
        modes_on_grids(modes, np.unique(modes.dof[:, 0]), "SI")


def test_mode_shape_units():
    """Mass-normalised in in-lbf-s -> mass-normalised in SI: Phi^T M Phi = I in both."""
    from fem_models.io.nastran import NastranModes, modes_on_grids
    from fem_models.io.units import unit_system
    rng = np.random.default_rng(0)
    A = rng.random((6, 6))
    M = A @ A.T + 6 * np.eye(6)                          # lbf s^2/in
    K = np.diag([1.0, 2.0, 3.0, 4.0, 5.0, 6.0]) * 1e4    # lbf/in
    import scipy.linalg as sla
    lam, phi = sla.eigh(K, M)
    dof = np.array([[g, c] for g in (7, 9) for c in (1, 2, 3)])
    omega, Phi = modes_on_grids(NastranModes(lam, phi, dof), np.array([7, 9]), "in-lbf-s")
    u = unit_system("in-lbf-s")
    assert np.allclose(Phi.T @ (M * u.f_m) @ Phi, np.eye(6), atol=1e-12)
    assert np.allclose(omega ** 2, lam, rtol=1e-14)
    assert np.allclose(Phi.T @ (K * u.f_K) @ Phi, np.diag(lam), rtol=1e-12)
