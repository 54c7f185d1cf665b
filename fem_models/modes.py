"""Modes and exact residual flexibility of the assembled FE system -> ``masv.ModalData`` (SPEC 6.4).

* Lowest modes of ``K phi = omega^2 M phi`` by sparse shift-invert Lanczos (ARPACK ``eigsh``, from
  the seeded start vector :func:`arpack_start`, so the modes are bit-identical run to run) with
  the shift below zero (``K - sigma M`` is positive definite although K is singular), mass
  normalised, sorted.  ``K`` has exactly ``2 n_e`` zero eigenvalues (the gimbal angles carry no
  stiffness and the clamped structure is positive definite), ``2 n_e + 6`` for a free (flight)
  structure (:attr:`FESystem.n_rigid`); the solver must find exactly that many below
  ``rigid_tol_hz``, else ValidationError.  Their frequencies are set to exactly 0 and their vectors
  replaced by the exact null-space basis (:func:`rigid_basis`), which spans the same space: first
  ``E_beta (A^T I_G A)^{-1/2}`` per engine (pure pitch / yaw rotations when the engine is
  axisymmetric), then, free, the 6 vehicle rigid-body motions (:func:`fem_models.system.rigid_body_motion`
  about the centre of mass) made M-orthogonal to the gimbal modes and M-orthonormal.
* ``gamma = Phi^T B`` (K, m), ``psi_beta, psi_0, phi_0 = rows Phi`` (3, K) per engine.
* Exact residual (one sparse Cholesky factor of the stiffness with the gimbal angles held, ``K_c``; free: the
  interface's 6 master DoFs held too, a statically determinate support, so ``K_c`` is the clamped
  stiffness and ``P`` removes every rigid mode: the inertia-relief form of SPEC 6.4):
  ``P = I - M Phi_r Phi_r^T`` (inertia relief), ``G = pad(K_c^-1)`` (zeros on the gimbal rows),
  ``C_full = (P B)^T G (P B) = sum_{all elastic} gamma gamma^T / omega^2``,
  ``R_res = C_full - sum_{computed elastic} gamma_k gamma_k^T / omega_k^2``; ``S_res,e`` the same
  with the rows ``psi_tilde_e`` in place of ``B^T``.
"""
from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from masv.modal_data import EngineModal, ModalData
from masv.partition import effective_stiffness
from masv.physics import modal_load_stiffness
from masv.validation import ValidationError

from .system import FESystem, assemble_system, rigid_body_motion

RIGID_TOL_HZ = 1e-3


def _as_system(system_or_mesh, hardware, patch_model) -> FESystem:
    if isinstance(system_or_mesh, FESystem):
        return system_or_mesh
    if hardware is None:
        raise ValidationError("hardware", "a StructureMesh needs the hardware to couple the engines")
    return assemble_system(system_or_mesh, hardware, patch_model=patch_model)


def rigid_basis(system: FESystem) -> np.ndarray:
    """Exact M-orthonormal basis (nq, ``system.n_rigid``) of the null space of K: the gimbal
    rotations, then (free structure) the vehicle's rigid-body motions (module docstring)."""
    nq = system.n_dofs
    cols = []
    M = system.M
    for e in system.engines:
        E = np.zeros((nq, 2))
        E[e.beta_index, [0, 1]] = 1.0
        Mbb = E.T @ (M @ E)
        w, V = np.linalg.eigh(Mbb)
        cols.append(E @ (V @ np.diag(w ** -0.5) @ V.T))
    G = np.hstack(cols)
    if system.boundary != "free":
        return G
    R = vehicle_rigid_modes(system)
    R = R - G @ (G.T @ (M @ R))                        # M-orthogonal to the gimbal modes
    w, V = np.linalg.eigh(R.T @ (M @ R))
    return np.hstack([G, R @ (V @ np.diag(w ** -0.5) @ V.T)])


def vehicle_mass_matrix(system: FESystem, point=None) -> np.ndarray:
    """The vehicle's 6x6 rigid-body mass matrix ``R^T M R`` about ``point`` (gimbals locked)."""
    R = rigid_body_motion(system, point)
    Mr = R.T @ (system.M @ R)
    return 0.5 * (Mr + Mr.T)


def vehicle_rigid_modes(system: FESystem) -> np.ndarray:
    """The vehicle's rigid-body motions about its centre of mass (nq, 6), gimbals locked:
    translations and rotations about the principal axes, mass normalised (``Phi^T M Phi = I``)."""
    Mr = vehicle_mass_matrix(system)
    m = Mr[0, 0]
    c = np.array([Mr[5, 1], Mr[3, 2], Mr[4, 0]]) / m     # m [c]x block -> c
    R = rigid_body_motion(system, c)
    I_c = (R[:, 3:].T @ (system.M @ R[:, 3:]))
    w, V = np.linalg.eigh(0.5 * (I_c + I_c.T))
    return np.hstack([R[:, :3] / np.sqrt(m), R[:, 3:] @ V / np.sqrt(w)])


#: Seed of the ARPACK start vectors: every eigensolve starts from the same vector, so two runs
#: give bit-identical modes (ARPACK's default start is random, from OS entropy).
ARPACK_SEED = 0


def arpack_start(n: int, dtype=float) -> np.ndarray:
    """Deterministic ARPACK start vector ``v0`` (n,): uniform in [-1, 1] from ``ARPACK_SEED``.

    The same distribution as ARPACK's own random start (a constant vector could be orthogonal to
    the antisymmetric modes of a symmetric structure and make Lanczos miss them), but seeded."""
    v0 = np.random.default_rng(ARPACK_SEED).uniform(-1.0, 1.0, size=int(n))
    return v0.astype(dtype)


class SparseCholesky:
    """Sparse Cholesky factor of a symmetric positive definite matrix (NGSolve's ``sparsecholesky``:
    its own fill-reducing ordering, supernodal, only ``L`` stored); ``solve(b)`` for ``b`` of shape
    ``(n,)`` or ``(n, k)``.

    FEM at scale: SuperLU, even in symmetric mode with minimum-degree ordering of
    ``A^T + A``, stores ``L`` and ``U`` with a poorer ordering.  Measured on a single-engine mesh of
    58,949 DoF (one process, CPU s): SuperLU 27.8 s and 65.9 M nonzeros in ``L + U`` (about 0.8 GB),
    this factor 7.9 s and 0.26 GB; the solutions agree to 1.3e-11 relative.  SuperLU's fill is the
    part of the FEM size sweep (``benchmarks/fem.py --sweep``) that grows fastest: with it
    ``estimate_mesh`` puts the 203,000-DoF core stage at 9.5 GB.

    From :data:`PARDISO_MIN_DOFS` unknowns on, :func:`spd_lu` uses MKL PARDISO's Cholesky instead
    (:mod:`fem_models.pardiso`; below it every number keeps its digits). First measured (``pypardiso``, already a dependency for the
    import's inertia check, METIS ordering, one thread) on the clamped core stage shifted by
    ``(2 pi)^2 M``, 194,538 DoF, a loaded machine: factor 11.4 s against this one's 39.9 s, one
    solve 0.34 s against 0.76 s, 64.8 M nonzeros in its ``L`` (0.52 GB) against this factor's 0.56 GB;
    solutions within 4.1e-12.
    """

    def __init__(self, A):
        import ngsolve
        import ngsolve.la as la

        # one thread: with NGSolve's default pool the factor differs run to run at 1e-13 (measured),
        # with one it is bit-identical run to run and process to process (the reports' promise).
        # The setting is the process's: NGSolve's assembly gives the same bits with it (checked).
        ngsolve.SetNumThreads(1)

        A = sp.coo_matrix(A)
        n = A.shape[0]
        if A.shape != (n, n):
            raise ValidationError("A", f"expected a square matrix, got {A.shape}")
        self.shape = (n, n)
        self._A = la.SparseMatrixd.CreateFromCOO(A.row.astype(np.int64), A.col.astype(np.int64),
                                                 A.data.astype(float), n, n)
        self._inv = self._A.Inverse(inverse="sparsecholesky")
        self._u, self._w = self._A.CreateColVector(), self._A.CreateColVector()

    @property
    def memory_bytes(self) -> int:
        """Bytes held by the factor (NGSolve's own count)."""
        return int(sum(m.host for m in self._inv.GetMemoryUsage()))

    def _solve1(self, b: np.ndarray) -> np.ndarray:
        self._u.FV().NumPy()[:] = b
        self._w.data = self._inv * self._u
        x = np.array(self._w.FV().NumPy())
        if not np.all(np.isfinite(x)):
            raise RuntimeError("sparse Cholesky: the matrix is singular or not positive definite")
        return x

    def solve(self, b) -> np.ndarray:
        b = np.asarray(b, float)
        if b.shape[0] != self.shape[0] or b.ndim not in (1, 2):
            raise ValidationError("b", f"expected shape ({self.shape[0]},) or ({self.shape[0]}, k), got {b.shape}")
        if b.ndim == 1:
            return self._solve1(b)
        return np.column_stack([self._solve1(b[:, j]) for j in range(b.shape[1])]) if b.shape[1] else b.copy()


#: From this many unknowns on, :func:`spd_lu` factorises with MKL PARDISO
#: (:class:`fem_models.pardiso.PardisoCholesky`), below it with NGSolve's sparse Cholesky.
#: Measured idle on this machine (clamped core stage shifted by ``(2 pi)^2 M``, one thread each):
#: at 23,690 unknowns PARDISO 1.34 s against 1.05 s (the MKL look-up is most of it), at 193,202
#: factor 5.5 s against 15.6 s and one solve 0.11 s against 0.25 s, solutions within 4.9e-12.
#: Every embedded case (the largest, the core stage, has about 15,000 FE DoF) stays on NGSolve's
#: factor and keeps its digits.
PARDISO_MIN_DOFS = 50_000


def _factor_name(n: int) -> str:
    return "MKL PARDISO Cholesky" if n >= PARDISO_MIN_DOFS else "NGSolve sparse Cholesky"


def spd_lu(A):
    """Factor of a symmetric positive definite matrix (``K - sigma M`` with ``sigma < 0``, the
    stiffness with the gimbals held) with a ``solve(b)`` method: :class:`SparseCholesky` below
    :data:`PARDISO_MIN_DOFS` unknowns, :class:`fem_models.pardiso.PardisoCholesky` from there on.

    Before the FEM-at-scale work this was SuperLU in symmetric mode with minimum-degree ordering
    of ``A^T + A`` (half the fill of COLAMD on the 15k-DoF core stage); the sparse Cholesky has
    again 3x less memory and is 3.5x faster at 59k DoF, solutions within 1.3e-11; PARDISO is a
    further 2.8x on the factor and 2.2x on a solve at 193k DoF."""
    if A.shape[0] >= PARDISO_MIN_DOFS:
        from .pardiso import PardisoCholesky

        return PardisoCholesky(A)
    return SparseCholesky(A)


#: Default shift of the shift-invert Lanczos solve, (rad/s)^2: below zero, so ``K - sigma M`` is
#: positive definite with the gimbal (zero-frequency) modes present.
DEFAULT_SIGMA = -1.0 * (2 * np.pi) ** 2


def solve_modes(system: FESystem, n_modes: int, *, sigma: float | None = None, progress=None, factor=None):
    """The lowest ``n_modes`` eigenpairs ``(omega2 (k,), Phi (nq, k))`` by shift-invert Lanczos.

    ``factor``: a factor of ``K - sigma M`` already computed (:func:`spd_lu`), reused when the solve
    is repeated with more modes (``compute_modal_data(f_max_hz=...)``)."""
    nq = system.n_dofs
    n_modes = int(n_modes)
    if not 1 <= n_modes < nq - 1:
        raise ValidationError("n_modes", f"expected 1..{nq - 2}, got {n_modes}")
    if sigma is None:
        # below zero, a fraction of the smallest structural stiffness-to-mass ratio scale
        sigma = DEFAULT_SIGMA
    if progress:
        progress(f"eigsh: {n_modes} modes of {nq} DoF (shift {sigma:.3g})")
    t0 = time.perf_counter()
    K, M = system.K.tocsc(), system.M.tocsc()
    lu = spd_lu(K - sigma * M) if factor is None else factor   # the shift-invert operator, one factorisation
    OPinv = spla.LinearOperator((nq, nq), matvec=lu.solve, dtype=float)
    w, V = spla.eigsh(K, k=n_modes, M=M, sigma=sigma, which="LM", v0=arpack_start(nq), OPinv=OPinv)
    del lu, OPinv
    order = np.argsort(w)
    w, V = w[order], V[:, order]
    nrm = np.sqrt(np.einsum("ij,ij->j", V, system.M @ V))
    V = V / nrm
    if progress:
        progress(f"eigsh: done in {time.perf_counter() - t0:.1f} s, highest {np.sqrt(max(w[-1], 0)) / 2 / np.pi:.2f} Hz")
    return w, V


def _kept_dofs(system: FESystem) -> np.ndarray:
    held = np.zeros(system.n_dofs, bool)
    held[system.beta_index] = True
    held[system.interface_index] = True          # free: a statically determinate support (SPEC 6.4)
    return np.flatnonzero(~held)


def held_stiffness_factor(system: FESystem):
    """Factor of ``K_c``: the stiffness with the gimbal angles (and a free structure's interface)
    held, SPEC 6.4 (:func:`spd_lu`)."""
    keep = _kept_dofs(system)
    return spd_lu(system.K[keep][:, keep].tocsc())


def relieved_shapes(system: FESystem, Phi_r: np.ndarray, loads: np.ndarray, *, lu=None):
    """Inertia-relieved static shapes ``G P loads`` (nq, s) of the load vectors ``loads`` (nq, s) and
    the factor ``lu`` of ``K_c`` (module docstring: ``P = I - M Phi_r Phi_r^T``, ``G = pad(K_c^-1)``,
    zeros on the held rows).  One factorisation serves every call that passes ``lu`` back."""
    keep = _kept_dofs(system)
    if lu is None:
        lu = held_stiffness_factor(system)
    PL = project_rigid(system, Phi_r, loads)
    X = np.zeros_like(PL)
    X[keep] = lu.solve(np.ascontiguousarray(PL[keep]))
    return X, lu


def project_rigid(system: FESystem, Phi_r: np.ndarray, X: np.ndarray) -> np.ndarray:
    """``P X = X - M Phi_r (Phi_r^T X)``: loads in equilibrium with the rigid modes' inertia."""
    return X - (system.M @ Phi_r) @ (Phi_r.T @ X)


def residual_flexibility(system: FESystem, Phi_r: np.ndarray, rows: np.ndarray, *, lu=None):
    """``(P rows^T)^T G (P B)`` and ``(P B)^T G (P B)``: exact elastic flexibility, one factorisation.

    Parameters
    ----------
    Phi_r : (nq, r) M-orthonormal rigid modes.
    rows : (nq, s) further load/response vectors (e.g. ``psi_tilde^T`` of all engines).

    Returns
    -------
    C_BB (m, m), C_RB (s, m), lu
    """
    X, lu = relieved_shapes(system, Phi_r, system.B, lu=lu)
    C_BB = project_rigid(system, Phi_r, system.B).T @ X
    C_RB = project_rigid(system, Phi_r, rows).T @ X
    return 0.5 * (C_BB + C_BB.T), C_RB, lu


def gimbal_port_loads(system: FESystem) -> np.ndarray:
    """The load vectors of every gimbal port (nq, 8 n_e): per engine the gimbal translation
    ``phi_0^T`` (3, thrust at the gimbal), the structure-side rotation ``psi_0^T`` (3) and the two
    gimbal angles (the relative rotation ``psi_tilde = [a1 a2] beta``).  Their span holds every load
    that SPEC 4.2 puts on the engine and the structure at the gimbal: the gimbal spring and damper
    (``psi_tilde^T``), gravity and ``tau_ext`` on the engine (``psi_beta^T = psi_0^T + psi_tilde^T``)
    and the follower thrust (``phi_0^T``)."""
    cols = []
    nq = system.n_dofs
    for e in system.engines:
        E = np.zeros((nq, 2))
        E[e.beta_index, [0, 1]] = 1.0
        cols += [e.phi_0.T.toarray(), e.psi_0.T.toarray(), E]
    return np.hstack(cols) if cols else np.zeros((nq, 0))


#: A gimbal-port static shape is kept as a residual vector when the part of it that the computed
#: modes do not span has at least this fraction of its M-norm (squared); below it the computed modes
#: already carry it and a further vector would be rounding noise.
RESVEC_RTOL = 1e-12


def residual_vectors(system: FESystem, Phi: np.ndarray, shapes: np.ndarray):
    """Residual vectors (Nastran RESVEC, SPEC 4.6) of the static ``shapes`` (nq, s) against the
    computed modes ``Phi`` (nq, K, M-orthonormal): the shapes M-orthogonalised against ``Phi`` (two
    Gram-Schmidt passes), reduced to an M-orthonormal basis of their span (directions below
    :data:`RESVEC_RTOL` dropped), then diagonalised with K and M.  Returns ``(w2 (r,), Z (nq, r))``,
    ``Z^T M Z = I``, ``Z^T K Z = diag(w2)``, ``Phi^T M Z = 0`` (so ``Phi^T K Z = 0`` too).

    By the min-max principle every ``w2`` is at least the eigenvalue of the first mode not in
    ``Phi`` when ``Phi`` holds the lowest modes, so the vectors sort after the computed modes."""
    M, K = system.M, system.K
    X = np.array(shapes, float)
    norm0 = np.einsum("ij,ij->j", X, M @ X)
    X = X[:, norm0 > 0]
    norm0 = norm0[norm0 > 0]
    for _ in range(2):
        X = X - Phi @ (Phi.T @ (M @ X))
    X = X / np.sqrt(norm0)
    G = X.T @ (M @ X)
    w, V = np.linalg.eigh(0.5 * (G + G.T))
    big = w > RESVEC_RTOL * max(1.0, w.max(initial=0.0))
    if not np.any(big):
        return np.zeros(0), np.zeros((system.n_dofs, 0))
    Y = X @ (V[:, big] / np.sqrt(w[big]))
    Kr = Y.T @ (K @ Y)
    w2, U = np.linalg.eigh(0.5 * (Kr + Kr.T))
    Z = Y @ U
    return w2, Z


def compute_modal_data(system_or_mesh, hardware=None, *, n_modes: int | None = None, f_max_hz: float | None = None,
                       zeta: float = 0.005, residual: bool = True, gimbal_residual: bool = True,
                       patch_model: str | None = None, progress=None, return_modes: bool = False):
    """Modal data of engines + structure (SPEC 4.1, 6.4).

    Parameters
    ----------
    system_or_mesh : FESystem or StructureMesh
        With a mesh, ``hardware`` is required and :func:`assemble_system` is called.
    n_modes : int, optional
        Number of modes including the ``2 n_e`` gimbal modes (default ``2 n_e + 20``).
    f_max_hz : float, optional
        Keep every mode up to this frequency (the solve is repeated with more modes until the
        highest computed mode exceeds it); overrides ``n_modes``.
    zeta : float
        Modal damping ratio of the elastic modes (the rigid modes get 0).
    residual : bool
        Compute the exact residual flexibility ``R_res``, ``S_res``.
    gimbal_residual : bool
        Append the gimbal ports' residual vectors (SPEC 4.6, :func:`modal_data_from_modes`).
    return_modes : bool
        Return ``(modal, (w2, V))``: also the eigenpairs, for :func:`mode_count_study`.
    """
    system = _as_system(system_or_mesh, hardware, patch_model)
    n_r = system.n_rigid
    t0 = time.perf_counter()
    if f_max_hz is not None:
        k = max(n_r + 10, n_modes or 0)
        factor = spd_lu(system.K.tocsc() - DEFAULT_SIGMA * system.M.tocsc())    # once for every repeat
        while True:
            w2, V = solve_modes(system, min(k, system.n_dofs - 2), progress=progress, factor=factor)
            if np.sqrt(max(w2[-1], 0.0)) > 2 * np.pi * f_max_hz or k >= system.n_dofs - 2:
                break
            k = 2 * k
        del factor
        keep = np.sqrt(np.maximum(w2, 0)) <= 2 * np.pi * f_max_hz
        keep[:n_r] = True
        w2, V = w2[keep], V[:, keep]
    else:
        k = n_r + 20 if n_modes is None else int(n_modes)
        w2, V = solve_modes(system, k, progress=progress)
    t_eig = time.perf_counter() - t0
    md = modal_data_from_modes(system, w2, V, zeta=zeta, residual=residual, gimbal_residual=gimbal_residual,
                               progress=progress,
                               provenance={"solver": "scipy eigsh shift-invert Lanczos (sigma < 0) + exact residual, "
                                                     + _factor_name(system.n_dofs), "t_eigen_s": f"{t_eig:.3f}"})
    return (md, (w2, V)) if return_modes else md


@dataclass(frozen=True)
class FEStatics:
    """The static solutions a modal data set needs, independent of the modes (SPEC 6.4, 4.6):
    the inertia-relieved shapes of the gimbal-port loads (nq, 8 n_e), the stroke compliance
    ``C_BB`` (m, m) and the gimbal-angle rows' ``C_RB`` (3 n_e, m) of every elastic mode."""

    port_shapes: np.ndarray
    C_BB: np.ndarray
    C_RB: np.ndarray


def fe_statics(system: FESystem, Phi_r: np.ndarray, *, lu=None) -> FEStatics:
    """:class:`FEStatics` of ``system`` (``Phi_r``: its M-orthonormal rigid modes), one factor."""
    shapes, lu = relieved_shapes(system, Phi_r, gimbal_port_loads(system), lu=lu)
    rows = (sp.vstack([e.psi_tilde for e in system.engines]).T.toarray() if system.engines
            else np.zeros((system.n_dofs, 0)))
    C_BB, C_RB, _ = residual_flexibility(system, Phi_r, rows, lu=lu)
    return FEStatics(shapes, C_BB, C_RB)


def modal_data_from_modes(system: FESystem, w2: np.ndarray, V: np.ndarray, *, zeta: float = 0.005,
                          residual: bool = True, gimbal_residual: bool = True, progress=None,
                          provenance: dict | None = None, statics: "FEStatics | None" = None) -> ModalData:
    """Modal data (SPEC 4.1, 6.4) from given eigenpairs ``K V = M V diag(w2)`` of the system, sorted,
    M-orthonormal: computed here (:func:`compute_modal_data`) or imported (the modal route,
    :mod:`fem_models.io.modal`).  The ``2 n_e`` zero modes are replaced by the exact gimbal null
    space (:func:`rigid_basis`); the residual flexibility covers every mode not in ``V``.

    ``gimbal_residual`` (default on, SPEC 4.6): the gimbal ports' residual vectors
    (:func:`gimbal_port_loads`, :func:`residual_vectors`) are appended after the computed modes
    (``ModalData.n_residual_vectors``), so the gimbal spring and damper, gravity, thrust and
    ``tau_ext`` act on the structure's exact static compliance at the gimbal, as the actuator forces
    do through ``R_res``; ``R_res`` and ``S_res`` then cover what neither the modes nor the vectors
    hold (``S_res`` vanishes to rounding: the gimbal rotation's static shapes are in the basis).
    Off, the gimbal loads act on the computed modes only: the paper's form.

    ``statics``: the static solutions of the system (:func:`fe_statics`), when several mode sets of
    one system are made (:func:`mode_count_study`): they do not depend on the modes."""
    n_e = len(system.engines)
    n_r = system.n_rigid
    hw = system.hardware
    tol = (2 * np.pi * RIGID_TOL_HZ) ** 2
    n_zero = int(np.sum(np.abs(w2) < tol))
    if n_zero != n_r:
        raise ValidationError("modes", f"expected exactly {n_r} zero-frequency (gimbal{' + vehicle rigid-body' if system.boundary == 'free' else ''}) modes for {n_e} engines, "
                                       f"found {n_zero} below {RIGID_TOL_HZ} Hz (lowest: {np.sqrt(np.abs(w2[:n_r + 2])) / 2 / np.pi} Hz)")
    if np.any(w2[n_r:] <= 0):
        raise ValidationError("modes", "negative eigenvalue among the elastic modes")
    Phi_r = rigid_basis(system)
    Phi = np.hstack([Phi_r, V[:, n_r:]])
    omega = np.concatenate([np.zeros(n_r), np.sqrt(w2[n_r:])])
    n_rv = 0
    t1 = time.perf_counter()
    if statics is None and (residual or (gimbal_residual and n_e)):
        if progress:
            progress("static shapes of the actuator and gimbal-port loads: one sparse Cholesky factor of K "
                     "with the gimbal angles held")
        statics = fe_statics(system, Phi_r)
    if gimbal_residual and n_e:
        w2z, Z = residual_vectors(system, Phi, statics.port_shapes)
        if w2z.size and w2z[0] < w2[-1] * (1 - 1e-9):
            raise ValidationError("modes", f"a gimbal residual vector lies at {np.sqrt(max(w2z[0], 0)) / 2 / np.pi:.6g} Hz, "
                                           f"below the highest mode given ({np.sqrt(w2[-1]) / 2 / np.pi:.6g} Hz): the modes "
                                           "are not the lowest of the model (one is missing below that frequency); give the "
                                           "lowest modes, or switch the residual vectors off (gimbal_residual = false)")
        Phi = np.hstack([Phi, Z])
        omega = np.concatenate([omega, np.sqrt(w2z)])
        n_rv = int(w2z.size)
    gamma = Phi.T @ system.B
    engines = []
    for e in system.engines:
        engines.append(EngineModal(
            name=e.name, psi_beta=np.asarray(e.psi_beta @ Phi), psi_0=np.asarray(e.psi_0 @ Phi),
            phi_0=np.asarray(e.phi_0 @ Phi), mass=e.mass_properties.mass, r_cg=e.mass_properties.cg,
            thrust=e.thrust, u0=e.u0, axes=e.axes, K_n=e.K_n, D_n=e.D_n))
    R_res = S_res = None
    if residual:
        C_BB, C_RB = statics.C_BB, statics.C_RB
        ge = gamma[n_r:] / omega[n_r:, None] ** 2
        R_res = C_BB - gamma[n_r:].T @ ge
        R_res = 0.5 * (R_res + R_res.T)
        S = C_RB - np.vstack([en.psi_tilde[:, n_r:] for en in engines]) @ ge
        S_res = S.reshape(n_e, 3, -1)
    t_res = time.perf_counter() - t1
    zetas = np.where(omega > 0, float(zeta), 0.0)
    prov = dict(system.provenance)
    prov.update(provenance or {})
    prov.update({"n_modes": f"{omega.size}", "t_residual_s": f"{t_res:.3f}", "residual": f"{residual}",
                 "gimbal_residual_vectors": (f"{n_rv} (static shapes of the gimbal-port loads, SPEC 4.6)"
                                             if gimbal_residual else "off (the gimbal loads act on the computed modes only)"),
                 "rigid_basis": "exact gimbal null space, M-orthonormal per engine" + (
                     "; then the 6 vehicle rigid-body modes (principal axes about the centre of mass, "
                     "M-orthogonal to the gimbal modes)" if system.boundary == "free" else "")})
    return ModalData(omega=omega, zeta=zetas, gamma=gamma, actuator_names=system.actuator_names,
                     actuator_engine=system.actuator_engine, engines=tuple(engines), R_res=R_res, S_res=S_res,
                     gravity=hw.gravity, rigid_tol_hz=RIGID_TOL_HZ, provenance=prov,
                     n_body_modes=n_r - 2 * n_e, n_residual_vectors=n_rv)


def mode_count_study(system: FESystem, w2: np.ndarray, V: np.ndarray, counts, *, gimbal_residual: bool = True,
                     zeta: float = 0.0, statics: "FEStatics | None" = None) -> list[ModalData]:
    """The modal data of the lowest ``n`` eigenpairs ``(w2, V)`` for each ``n`` of ``counts``
    (rigid modes included), each with its own exact residual and, with ``gimbal_residual``, its own
    residual vectors (V10's convergence with the FEM mode count): one set of static solutions
    (:func:`fe_statics`, computed here unless given) serves every count."""
    for n in counts:
        if not system.n_rigid < int(n) <= w2.size:
            raise ValidationError("counts", f"expected mode counts {system.n_rigid + 1}..{w2.size}, got {int(n)}")
    statics = statics or fe_statics(system, rigid_basis(system))
    return [modal_data_from_modes(system, w2[:int(n)], V[:, :int(n)], zeta=zeta, residual=True,
                                  gimbal_residual=gimbal_residual, statics=statics) for n in counts]


# -- derived frequencies (SPEC 4.3), used for calibration and tests ---------------------------

def _k_tilde(modal: ModalData, idx) -> np.ndarray:
    return modal_load_stiffness(modal.engines, modal.gravity, idx)


def static_compliance(modal: ModalData, n_dynamic: int) -> np.ndarray:
    """``C_s = R_res + sum_{k >= n_dynamic} gamma_k gamma_k^T / omega_k^2`` (m, m)."""
    if modal.R_res is None:
        raise ValidationError("R_res", "the modal data carry no residual flexibility")
    g = modal.gamma[n_dynamic:]
    return modal.R_res + g.T @ (g / modal.omega[n_dynamic:, None] ** 2)


def rigid_frequencies_hz(modal: ModalData, K_ac) -> tuple[np.ndarray, np.ndarray]:
    """Pendulum and load-resonance frequencies (Hz) with only the rigid modes dynamic (SPEC 4.3).

    Pendulum: eigenfrequencies of ``K_tilde + Gamma K_0 Gamma^T``, ``K_0 = (K_ac^-1 + C_s)^-1``;
    load resonance: ``K_tilde + Gamma C_s^-1 Gamma^T`` (actuators rigid).  ``K_ac`` (m,) N/m.
    """
    n_r = modal.n_rigid
    idx = np.arange(n_r)
    C = static_compliance(modal, n_r)
    G = modal.gamma[:n_r]
    Kt = _k_tilde(modal, idx)
    K0 = effective_stiffness(K_ac, C)                      # paper Eq. 58

    fp = np.sqrt(np.abs(np.linalg.eigvals(Kt + G @ K0 @ G.T).real)) / 2 / np.pi
    fl = np.sqrt(np.abs(np.linalg.eigvals(Kt + G @ np.linalg.solve(C, G.T)).real)) / 2 / np.pi
    nb = modal.n_body_modes                                # a free vehicle's rigid-body modes stay at 0 Hz
    return np.sort(fp)[nb:], np.sort(fl)[nb:]


def full_fem_frequencies_hz(system: FESystem, n: int, *, actuator_stiffness=None, loads: bool = True,
                            sigma: float = -1.0) -> np.ndarray:
    """Lowest ``n`` eigenfrequencies (Hz) of the full FEM with actuators as springs (V6 reference).

    Uses ``K + B diag(K_ac) B^T + K_geo``; ``K_geo`` (follower thrust) is not symmetric, so with
    thrust the general sparse eigensolver is used.
    """
    Kt = system.stiffness(actuator_stiffness=actuator_stiffness, loads=loads)
    sym = abs(Kt - Kt.T).max() <= 1e-12 * abs(Kt).max()
    if sym:
        w2 = spla.eigsh(Kt.tocsc(), k=n, M=system.M.tocsc(), sigma=sigma, which="LM", return_eigenvectors=False,
                        v0=arpack_start(Kt.shape[0]))
    else:
        w2 = spla.eigs(Kt.tocsc(), k=n, M=system.M.tocsc(), sigma=sigma, which="LM", return_eigenvectors=False,
                       v0=arpack_start(Kt.shape[0]))
        w2 = w2.real
    return np.sort(np.sqrt(np.abs(w2))) / 2 / np.pi
