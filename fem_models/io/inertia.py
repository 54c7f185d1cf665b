"""Inertia (numbers of positive, negative eigenvalues) of a sparse symmetric matrix, and the
imported stiffness's semi-definite check built on it.

:func:`inertia` factorises ``A = P L D L^T P^T`` with MKL PARDISO (``pypardiso``'s binding of the
MKL runtime; real symmetric indefinite ``mtype = -2``, METIS nested-dissection ordering, Bunch-
Kaufman 1x1 / 2x2 pivoting) and reads the numbers of positive and negative eigenvalues of ``D``
(``iparm(22)``, ``iparm(23)``), which by Sylvester's law of inertia are those of ``A``.  One thread
(``mkl_domain_set_num_threads(1, MKL_DOMAIN_PARDISO)``): with two, the parallel ordering changes
the factor's fill run to run (measured: 63.9 M against 64.8 M nonzeros in ``L`` at 194,538 DoF);
the inertia is an integer either way, but the check's cost and memory should not vary.

Measured on the 202,980-DoF core stage (clamped ``K_ff`` of 194,538 DoF, 2 cores, other work
running): PARDISO 9.5-11 s, peak RSS 0.96 GB (the matrix included), 64.8 M nonzeros in ``L``;
SuperLU without pivoting (the check before, ``splu(diag_pivot_thresh=0)`` with minimum-degree
ordering of ``A^T + A``) 123.6 s idle.  PARDISO's SPD Cholesky (``mtype = 2``) is 9.3 s, no faster
than the indefinite factorisation, and reports no inertia: not used.  NGSolve's
``sparsecholesky`` is ``L D L^T`` without pivoting and factorises indefinite matrices silently.
The modes step cannot reuse this factor: it factorises other matrices (the coupled system with
the gimbal angles, the rigid patches condensed on their masters and the engine masses, shifted by
``-sigma M``; then that stiffness with the gimbals held), which only share the structure's
pattern, so at most the METIS ordering could be shared, and only with PARDISO in both
(:class:`fem_models.modes.SparseCholesky` records what PARDISO would cost there).

:func:`check_semidefinite` (SPEC 6.1): the stiffness of an imported model must be positive
semi-definite with exactly the rigid-body null space of its boundary:

* clamped: ``K_c`` = K without the clamp DoF is positive definite;
* free (flight): K has exactly the 6 rigid-body zero modes.  Holding a statically determinate
  support (3 non-collinear nodes, 6 DoF on which the rigid motions ``R`` are independent,
  :func:`determinate_support`) gives ``K_c``; with ``K R = 0`` (:func:`~fem_models.io.assemble.check_rigid_body`),
  ``K_c`` is positive definite if and only if K is positive semi-definite with null space
  ``span R`` (a null vector ``y`` of K vanishing on the support is ``R a`` with ``R_S a = 0``, so
  ``a = 0``).  So both cases are the same test on ``K_c``.

A singular ``K_c`` (a mechanism, or a clamp that does not hold every rigid motion) gives pivots at
the rounding level, of either sign: the inertia of ``K_c`` alone cannot tell it from an
indefinite K.  With the mass matrix the check counts, from the inertia of ``K_c - s M_c``, the
eigenvalues of ``K_c phi = lambda M_c phi`` below ``s``: first at ``s = +(2 pi f_m)^2`` (the
normal path, one factorisation: no eigenvalue below ``f_m`` -> pass), and only when some are
found again at ``s = -(2 pi f_m)^2``: those below are negative eigenvalues ("indefinite K"), the
others are zero-frequency modes ("a mechanism").  ``f_m = MECHANISM_HZ = 0.01 Hz`` lies far above
the rounding level of a zero eigenvalue (the modes' rigid-mode tolerance is 1e-3 Hz,
:data:`fem_models.modes.RIGID_TOL_HZ`) and far below any structural mode.
"""
from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from masv.validation import ValidationError

#: Frequency (Hz) that separates zero-frequency (mechanism, rigid-body) modes from structural ones
#: in the semi-definite check (module docstring).
MECHANISM_HZ = 1e-2
_MKL_DOMAIN_PARDISO = 4


_SOLVER = []


def _solver():
    """The process's PARDISO handle, reset (``pt`` and ``iparm`` zeroed: a new factorisation).
    One per process: pypardiso looks the MKL runtime up on each construction (``find_library``
    and a recursive search of the environment, about 1 s)."""
    if not _SOLVER:
        try:
            from pypardiso import PyPardisoSolver
        except ImportError as exc:              # pragma: no cover - pinned in pyproject.toml
            raise ImportError("the semi-definite check needs pypardiso (MKL PARDISO): pip install pypardiso") from exc
        _SOLVER.append(PyPardisoSolver(mtype=-2))
    s = _SOLVER[0]
    s.pt[:] = 0
    s.iparm[:] = 0
    s.set_matrix_type(-2)
    s.libmkl.MKL_Domain_Set_Num_Threads(1, _MKL_DOMAIN_PARDISO)
    s.set_iparm(1, 1)        # own parameters; the unset ones are 0 (PARDISO's defaults for mtype -2)
    s.set_iparm(2, 2)        # METIS nested dissection
    s.set_iparm(10, 8)       # pivot perturbation 1e-8 (the symmetric default)
    s.set_iparm(21, 1)       # Bunch-Kaufman 1x1 and 2x2 pivoting
    return s


def inertia(A) -> tuple[int, int, int]:
    """``(n_positive, n_negative, n_perturbed)`` of the sparse symmetric matrix ``A`` (module
    docstring).  ``n_perturbed``: pivots PARDISO replaced (below 1e-8 of the norm): an exactly
    singular matrix; then the counts are not the inertia."""
    A = sp.csr_matrix(A, dtype=float)
    n = A.shape[0]
    if A.shape != (n, n):
        raise ValidationError("A", f"expected a square matrix, got {A.shape}")
    if n == 0:
        return 0, 0, 0
    # the upper triangle with every diagonal entry stored (PARDISO needs them, even zero ones)
    U = sp.triu(A, k=1, format="coo")
    i = np.arange(n)
    U = sp.csr_matrix((np.concatenate([U.data, A.diagonal()]), (np.concatenate([U.row, i]), np.concatenate([U.col, i]))),
                      shape=(n, n))
    U.sort_indices()
    s = _solver()
    try:
        s.factorize(U)
        ip = s.get_iparms()
        return int(ip[22]), int(ip[23]), int(ip[14])
    finally:
        s.free_memory(everything=True)


def determinate_support(nodes: np.ndarray, candidates: np.ndarray | None = None) -> np.ndarray:
    """6 DoF (indices into the ``3 n`` displacements) of a statically determinate support: three
    nodes far apart (the first candidate's farthest node, the node farthest from both, the node
    farthest from their line), and of their 9 DoF the 6 on which the rigid motions are best
    conditioned (QR with column pivoting of ``R_S^T``)."""
    from scipy.linalg import qr

    from .assemble import rigid_modes

    cand = np.arange(nodes.shape[0]) if candidates is None else np.asarray(candidates)
    p = nodes[cand]
    a = int(np.argmax(np.linalg.norm(p - p[0], axis=1)))
    b = int(np.argmax(np.linalg.norm(p - p[a], axis=1)))
    d = p[b] - p[a]
    d = d / np.linalg.norm(d)
    off = (p - p[a]) - np.outer((p - p[a]) @ d, d)
    c = int(np.argmax(np.linalg.norm(off, axis=1)))
    three = cand[[a, b, c]]
    dofs = (3 * three[:, None] + np.arange(3)).ravel()
    R = rigid_modes(nodes)[dofs]
    _, _, piv = qr(R.T, pivoting=True)
    chosen = np.sort(dofs[piv[:6]])
    if np.linalg.matrix_rank(rigid_modes(nodes)[chosen]) < 6:
        raise ValidationError("model.grids", "the grids are collinear: no statically determinate support")
    return chosen


def check_semidefinite(K: sp.csr_matrix, held_dofs: np.ndarray, M: sp.csr_matrix | None = None, *,
                       boundary: str = "clamped", where: str = "model.stiffness") -> tuple[int, int]:
    """``K`` without ``held_dofs`` (the clamp's DoF, or a :func:`determinate_support` of a free
    model) must be positive definite: error naming the count of negative eigenvalues (indefinite
    K) or of zero-frequency modes (a mechanism) otherwise (module docstring).  Without ``M`` the
    inertia of ``K_c`` alone is used (a singular ``K_c`` then reads as perturbed pivots or as
    negative ones).  Returns ``(n_negative, n_zero)``, ``(0, 0)`` on success."""
    n = K.shape[0]
    keep = np.ones(n, bool)
    keep[np.asarray(held_dofs, dtype=np.int64)] = False
    f = np.flatnonzero(keep)
    Kc = K[f][:, f]
    Mc = M[f][:, f] if M is not None else None
    what = "the clamped K" if boundary == "clamped" else "K (free: held on a statically determinate support)"
    s = (2.0 * np.pi * MECHANISM_HZ) ** 2
    if Mc is None:
        pos, neg, pert = inertia(Kc)
        below, neg_real = neg + pert + (f.size - pos - neg), neg
    else:
        pos, below, pert = inertia(Kc - s * Mc)
        if below == 0 and pert == 0 and pos == f.size:
            return 0, 0
        pos, neg_real, _ = inertia(Kc + s * Mc)
    if below == 0 and pert == 0:
        return 0, 0
    if neg_real:
        raise ValidationError(where, f"expected a positive semi-definite stiffness, {what} has {neg_real} negative "
                                     "eigenvalue(s) (indefinite K)")
    n_zero = max(below - neg_real, pert, 1)
    if boundary == "clamped":
        raise ValidationError(where, f"the clamped stiffness is singular ({n_zero} zero-frequency mode(s), below "
                                     f"{MECHANISM_HZ:g} Hz): a mechanism, or a clamp that does not hold every rigid motion")
    raise ValidationError(where, f"a free model has exactly the 6 rigid-body zero-frequency modes; this K has "
                                 f"{6 + n_zero} (below {MECHANISM_HZ:g} Hz): a mechanism (parts not connected, or "
                                 "connected by a hinge)")
