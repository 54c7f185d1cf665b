"""MKL PARDISO's Cholesky (fem_models.pardiso) for large FE models: it solves what
NGSolve's factor solves, refuses what is not positive definite, and is the same bits run to run."""
import numpy as np
import pytest
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from fem_models import modes
from fem_models.configs import load_config
from fem_models.modes import SparseCholesky, compute_modal_data
from fem_models.pardiso import PardisoCholesky
from fem_models.structures import build_structure
from fem_models.system import assemble_system
from masv.validation import ValidationError


def _laplacian(n: int, shift: float = 0.0) -> sp.csr_matrix:
    """The 2-D five-point Laplacian on an n x n grid (SPD, eigenvalues 8 sin^2 ... in (0, 8)) + shift I."""
    T = sp.diags([-np.ones(n - 1), 2 * np.ones(n), -np.ones(n - 1)], [-1, 0, 1])
    return (sp.kron(T, sp.eye(n)) + sp.kron(sp.eye(n), T) + shift * sp.eye(n * n)).tocsr()


@pytest.fixture(scope="module")
def single_system():
    hw = load_config("single-engine")
    return assemble_system(build_structure(hw, maxh=0.3), hw)


def test_solves_a_known_spd_system_one_and_many_columns():
    A = _laplacian(40)
    rng = np.random.default_rng(1)
    X = rng.standard_normal((A.shape[0], 4))
    F = PardisoCholesky(A)
    np.testing.assert_allclose(F.solve(A @ X), X, rtol=0, atol=1e-10 * np.abs(X).max())
    x1 = F.solve(A @ X[:, 1])
    assert x1.shape == (A.shape[0],)
    np.testing.assert_allclose(x1, X[:, 1], atol=1e-10 * np.abs(X).max())
    assert F.solve(np.zeros((A.shape[0], 0))).shape == (A.shape[0], 0)


def test_agrees_with_ngsolve_on_a_shifted_fe_stiffness(single_system):
    """The shift-invert operator of the Lanczos solve (K - sigma M, sigma < 0) of an FE model."""
    A = (single_system.K - modes.DEFAULT_SIGMA * single_system.M).tocsc()
    b = np.random.default_rng(2).standard_normal((A.shape[0], 3))
    xp, xn = PardisoCholesky(A).solve(b), SparseCholesky(A).solve(b)
    assert np.linalg.norm(xp - xn) <= 1e-10 * np.linalg.norm(xn)
    assert np.linalg.norm(A @ xp - b) <= 1e-10 * np.linalg.norm(b)


def test_same_bits_run_to_run(single_system):
    A = (single_system.K - modes.DEFAULT_SIGMA * single_system.M).tocsc()
    b = np.random.default_rng(3).standard_normal(A.shape[0])
    assert np.array_equal(PardisoCholesky(A).solve(b), PardisoCholesky(A).solve(b))


def test_two_factors_live_at_once():
    A, B = _laplacian(20), _laplacian(20, shift=1.0)
    FA, FB = PardisoCholesky(A), PardisoCholesky(B)
    b = np.ones(A.shape[0])
    np.testing.assert_allclose(A @ FA.solve(b), b, atol=1e-11)
    np.testing.assert_allclose(B @ FB.solve(b), b, atol=1e-11)
    FA.close()
    np.testing.assert_allclose(B @ FB.solve(b), b, atol=1e-11)
    with pytest.raises(RuntimeError, match="released"):
        FA.solve(b)


@pytest.mark.parametrize("make, what", [
    (lambda: _laplacian(10, shift=-1.0), "pivot"),                      # indefinite: eigenvalues in (-1, 7)
    (lambda: sp.diags([1.0, 0.0, 2.0]).tocsr(), "diagonal"),             # singular, zero diagonal
    (lambda: sp.diags([1.0, -3.0, 2.0]).tocsr(), "diagonal"),            # negative diagonal
    (lambda: sp.csr_matrix(np.ones((2, 3))), "square"),
])
def test_refuses_what_is_not_spd(make, what):
    with pytest.raises(ValidationError, match=what) as exc:
        PardisoCholesky(make())
    assert exc.value.field == "A"


def test_modal_data_through_pardiso_equals_ngsolve(single_system, monkeypatch):
    """Above ``PARDISO_MIN_DOFS`` spd_lu switches factor: the modes and the exact residual do not
    move (the threshold lowered here so the single-engine model crosses it)."""
    ref = compute_modal_data(single_system, n_modes=14)
    monkeypatch.setattr(modes, "PARDISO_MIN_DOFS", 10)
    assert isinstance(modes.spd_lu(sp.eye(20, format="csc")), PardisoCholesky)
    md = compute_modal_data(single_system, n_modes=14)
    np.testing.assert_allclose(md.frequencies_hz, ref.frequencies_hz, rtol=1e-10, atol=1e-9)
    np.testing.assert_allclose(np.abs(md.gamma), np.abs(ref.gamma), rtol=1e-7, atol=1e-9 * np.abs(ref.gamma).max())
    # relative to the matrix (its small off-diagonal entries are differences of larger numbers:
    # 2e-9 of themselves apart in a full run, 5e-11 of the diagonal)
    np.testing.assert_allclose(md.R_res, ref.R_res, rtol=0, atol=1e-9 * np.abs(ref.R_res).max())
    assert "PARDISO" in md.provenance["solver"]
