"""Sparse Cholesky factor of a large symmetric positive definite matrix by MKL PARDISO.

FEM at scale: the shift-invert operator ``K - sigma M`` of the Lanczos solve and the
held stiffness of the exact residual are the costs that grow fastest with the mesh
(``benchmarks/fem.py --sweep``).  NGSolve's supernodal sparse Cholesky
(:class:`fem_models.modes.SparseCholesky`) factorised the clamped 194,538-DoF core stage in 39.9 s;
PARDISO's (``mtype = 2``, real symmetric positive definite, METIS nested dissection) in 11.4 s, one
solve 0.34 s against 0.76 s, with solutions within 4.1e-12 (measured on the project's 2-core
machine).  :func:`fem_models.modes.spd_lu` uses this factor from :data:`fem_models.modes.PARDISO_MIN_DOFS`
unknowns on, below it NGSolve's (the embedded cases, up to 25,671 DoF, keep their digits).

Reproducibility: PARDISO runs on ONE thread here (``mkl_domain_set_num_threads(1, PARDISO)``), as
the import check does (:mod:`fem_models.io.inertia`): with two threads its parallel ordering and
reduction order change from run to run, and a report's numbers must not.  A matrix that is not
positive definite is refused (PARDISO's error -4, a zero or negative pivot) with a
``ValidationError``, never factored as something else.

Each factor owns its PARDISO handle (``pt``), so several factors can live at once (the Lanczos
operator and the residual's); ``close()`` (or garbage collection) releases its memory.  The MKL
runtime is looked up once per process through ``pypardiso`` (pinned in ``pyproject.toml``).
"""
from __future__ import annotations

import contextlib
import ctypes

import numpy as np
import scipy.sparse as sp

from masv.validation import ValidationError

_MKL_DOMAIN_PARDISO = 4
_LIB = []


def _pardiso():
    """The process's ``pardiso`` entry point (its ctypes signature set by pypardiso) and MKL."""
    if not _LIB:
        try:
            from pypardiso import PyPardisoSolver
        except ImportError as exc:              # pragma: no cover - pinned in pyproject.toml
            raise ImportError("large FE models need pypardiso (MKL PARDISO): pip install pypardiso") from exc
        s = PyPardisoSolver(mtype=2)
        _LIB.append((s._mkl_pardiso, s.libmkl))
    return _LIB[0]


class PardisoCholesky:
    """``A = L D L^T`` (PARDISO, real SPD, METIS, one thread) of a sparse symmetric positive definite
    ``A``; :meth:`solve` for ``b`` of shape ``(n,)`` or ``(n, k)`` (all columns in one call)."""

    def __init__(self, A):
        A = sp.csr_matrix(A, dtype=float)
        n = A.shape[0]
        if A.shape != (n, n) or n == 0:
            raise ValidationError("A", f"expected a non-empty square matrix, got {A.shape}")
        # the upper triangle with every diagonal entry stored (PARDISO reads only these)
        U = sp.triu(A, format="csr")
        U.sort_indices()
        if np.any(np.diff(U.indptr) == 0) or np.any(U.diagonal() <= 0):
            raise ValidationError("A", "expected a symmetric positive definite matrix: a diagonal entry is zero "
                                       "or negative")
        self.shape = (n, n)
        self._data = np.ascontiguousarray(U.data)
        self._ia = (U.indptr + 1).astype(np.int32)
        self._ja = (U.indices + 1).astype(np.int32)
        self._fn, lib = _pardiso()
        lib.MKL_Domain_Set_Num_Threads(1, _MKL_DOMAIN_PARDISO)
        self._pt = np.zeros(64, dtype=np.int64)
        self._iparm = np.zeros(64, dtype=np.int32)
        self._iparm[0] = 1          # own parameters; the unset ones are 0 (PARDISO's defaults for mtype 2)
        self._iparm[1] = 2          # METIS nested dissection
        self._iparm[34] = 0         # one-based indices
        self._open = False
        self._call(12, np.zeros((n, 1)))      # analysis and numerical factorisation
        self._open = True

    @property
    def memory_bytes(self) -> int:
        """Bytes of the factor (PARDISO's peak of the factorisation phase, ``iparm(16)``, KiB)."""
        return int(self._iparm[15]) * 1024

    def _call(self, phase: int, b: np.ndarray) -> np.ndarray:
        n = self.shape[0]
        b = np.asfortranarray(b, dtype=float)
        x = np.zeros_like(b)
        err = ctypes.c_int32(0)
        i32 = ctypes.POINTER(ctypes.c_int32)
        f64 = ctypes.POINTER(ctypes.c_double)
        self._fn(self._pt.ctypes.data_as(ctypes.POINTER(ctypes.c_int64)),
                 ctypes.byref(ctypes.c_int32(1)), ctypes.byref(ctypes.c_int32(1)),    # maxfct, mnum
                 ctypes.byref(ctypes.c_int32(2)), ctypes.byref(ctypes.c_int32(phase)),
                 ctypes.byref(ctypes.c_int32(n)), self._data.ctypes.data_as(f64),
                 self._ia.ctypes.data_as(i32), self._ja.ctypes.data_as(i32),
                 np.zeros(0, np.int32).ctypes.data_as(i32),                             # perm (unused)
                 ctypes.byref(ctypes.c_int32(b.shape[1] if b.ndim == 2 else 1)),
                 self._iparm.ctypes.data_as(i32), ctypes.byref(ctypes.c_int32(0)),      # msglvl
                 b.ctypes.data_as(f64), x.ctypes.data_as(f64), ctypes.byref(err))
        if err.value == -4:
            raise ValidationError("A", "expected a symmetric positive definite matrix: PARDISO met a zero or "
                                       "negative pivot")
        if err.value != 0:
            raise RuntimeError(f"PARDISO error {err.value} in phase {phase}")
        return x

    def solve(self, b) -> np.ndarray:
        b = np.asarray(b, float)
        if b.shape[0] != self.shape[0] or b.ndim not in (1, 2):
            raise ValidationError("b", f"expected shape ({self.shape[0]},) or ({self.shape[0]}, k), got {b.shape}")
        if not self._open:
            raise RuntimeError("the PARDISO factor was released")
        if b.ndim == 2 and b.shape[1] == 0:
            return b.copy()
        x = self._call(33, b.reshape(b.shape[0], -1))
        return np.ascontiguousarray(x).reshape(b.shape)

    def close(self) -> None:
        """Release PARDISO's memory of this factor."""
        if self._open:
            self._open = False
            self._call(-1, np.zeros((self.shape[0], 1)))

    def __del__(self):
        with contextlib.suppress(Exception):     # at interpreter shutdown ctypes may be gone already
            self.close()
