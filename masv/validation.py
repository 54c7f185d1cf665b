"""Input validation shared by every package.

All checks raise :class:`ValidationError` (a ``ValueError``) whose message starts with the
name of the offending field and states what was expected, so that a wrong configuration never
turns into a silent wrong answer.
"""
from __future__ import annotations

import numpy as np


class ValidationError(ValueError):
    """Invalid input; ``field`` names the offending field."""

    def __init__(self, field: str, message: str):
        self.field = field
        self.message = message
        super().__init__(f"{field}: {message}")

    def in_file(self, path) -> "ValidationError":
        """The same error with the file name in front of the field (``case.toml:analysis.zeta``)."""
        return ValidationError(f"{path}:{self.field}", self.message)


def as_array(field: str, value, shape=None, *, dtype=float) -> np.ndarray:
    """Return ``value`` as a finite read-only array of ``shape`` (``None`` entries are free)."""
    try:
        arr = np.array(value, dtype=dtype)
    except (TypeError, ValueError) as exc:
        raise ValidationError(field, f"expected a numeric array, got {value!r}") from exc
    if shape is not None:
        if arr.ndim != len(shape) or any(s is not None and s != n for s, n in zip(shape, arr.shape)):
            want = "(" + ", ".join("n" if s is None else str(s) for s in shape) + ")"
            raise ValidationError(field, f"expected shape {want}, got {arr.shape}")
    if np.issubdtype(arr.dtype, np.number) and not np.all(np.isfinite(arr)):
        raise ValidationError(field, "contains NaN or infinite values")
    arr.setflags(write=False)
    return arr


def positive(field: str, value) -> float:
    """A finite scalar > 0."""
    x = finite(field, value)
    if not x > 0:
        raise ValidationError(field, f"expected a positive value, got {x!r}")
    return x


def non_negative(field: str, value) -> float:
    """A finite scalar >= 0."""
    x = finite(field, value)
    if x < 0:
        raise ValidationError(field, f"expected a non-negative value, got {x!r}")
    return x


def finite(field: str, value) -> float:
    """A finite real scalar."""
    if isinstance(value, bool):
        raise ValidationError(field, f"expected a number, got {value!r}")
    try:
        x = float(value)
    except (TypeError, ValueError) as exc:
        raise ValidationError(field, f"expected a number, got {value!r}") from exc
    if not np.isfinite(x):
        raise ValidationError(field, f"expected a finite number, got {x!r}")
    return x


def symmetric(field: str, mat: np.ndarray, *, rtol: float = 1e-9) -> None:
    """Raise unless ``mat`` is symmetric to ``rtol`` relative to its largest entry."""
    scale = max(np.max(np.abs(mat)), 1e-300)
    if np.max(np.abs(mat - mat.T)) > rtol * scale:
        raise ValidationError(field, "expected a symmetric matrix")


def positive_semidefinite(field: str, mat: np.ndarray, *, rtol: float = 1e-9) -> None:
    """Raise unless the symmetric ``mat`` has no eigenvalue below ``-rtol * max|eig|``."""
    symmetric(field, mat)
    if mat.size == 0:
        return
    eig = np.linalg.eigvalsh(0.5 * (mat + mat.T))
    if eig.min() < -rtol * max(np.max(np.abs(eig)), 1e-300):
        raise ValidationError(field, f"expected a positive semidefinite matrix, smallest eigenvalue {eig.min():.3e}")


def unit_vector(field: str, value, *, atol: float = 1e-9) -> np.ndarray:
    """A 3-vector of unit length (to ``atol``)."""
    v = as_array(field, value, (3,))
    n = float(np.linalg.norm(v))
    if abs(n - 1.0) > atol:
        raise ValidationError(field, f"expected a unit vector, got length {n:.6g}")
    return v


def unique_names(field: str, names) -> tuple[str, ...]:
    """A tuple of distinct, non-empty strings."""
    names = tuple(names)
    for n in names:
        if not isinstance(n, str) or not n or any(c in n for c in ". \t\n[]"):
            raise ValidationError(field, f"expected non-empty names without '.', '[', ']' or blanks, got {n!r}")
    dup = sorted({n for n in names if names.count(n) > 1})
    if dup:
        raise ValidationError(field, f"names must be unique, repeated: {dup}")
    return names
