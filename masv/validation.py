"""Input validation shared by every package.

All checks raise :class:`ValidationError` (a ``ValueError``) whose message starts with the
name of the offending field and states what was expected, so that a wrong configuration never
turns into a silent wrong answer.
"""
from __future__ import annotations

import contextlib
import numbers

import numpy as np


class ValidationError(ValueError):
    """Invalid input; ``field`` names the offending field."""

    def __init__(self, field: str, message: str, *, path=None):
        self.field = field
        self.message = message
        self.path = path
        super().__init__(f"{field}: {message}")

    def in_file(self, path) -> "ValidationError":
        """The same error with the file name in front of the field (``case.toml:analysis.zeta``).

        An error that already names its file (raised while reading a file the first one refers
        to, e.g. a case's hardware file) is returned unchanged."""
        if self.path is not None:
            return self
        return ValidationError(f"{path}:{self.field}", self.message, path=path)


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


def check_keys(where: str, table, allowed, required=()) -> dict:
    """Raise unless ``table`` is a mapping whose keys lie in ``allowed`` and include ``required``.

    The single home of the "unknown / missing keys" rule of every TOML reader: the message names
    the table (``where``), the offending keys and the allowed ones.  Returns ``table``.
    """
    if not isinstance(table, dict):
        raise ValidationError(where, f"expected a table, got {_type_name(table)}")
    unknown = sorted(set(table) - set(allowed))
    if unknown:
        raise ValidationError(where, f"unknown keys {unknown}; allowed: {sorted(allowed)}")
    missing = sorted(set(required) - set(table))
    if missing:
        raise ValidationError(where, f"missing keys {missing}")
    return table


def _type_name(value) -> str:
    return {bool: "a boolean", str: "a string", dict: "a table", list: "an array"}.get(type(value), type(value).__name__)


def toml_number(field: str, value) -> float:
    """A finite TOML number (int or float; not a boolean, not a string): no silent coercion."""
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise ValidationError(field, f"expected a number, got {_type_name(value)} {value!r}")
    return finite(field, value)


def toml_integer(field: str, value, *, minimum: int | None = None, maximum: int | None = None) -> int:
    """A TOML integer (not a float, not a boolean) within ``[minimum, maximum]``."""
    if isinstance(value, bool) or not isinstance(value, numbers.Integral):
        raise ValidationError(field, f"expected an integer, got {_type_name(value)} {value!r}")
    if minimum is not None and value < minimum or maximum is not None and value > maximum:
        lo = "" if minimum is None else f">= {minimum}"
        hi = "" if maximum is None else f"<= {maximum}"
        raise ValidationError(field, f"expected an integer {' and '.join(x for x in (lo, hi) if x)}, got {value}")
    return int(value)


def toml_flag(field: str, value) -> bool:
    """A TOML boolean (``true``/``false``; not a string such as ``"no"``, not a number)."""
    if not isinstance(value, bool):
        raise ValidationError(field, f"expected true or false, got {_type_name(value)} {value!r}")
    return value


def toml_string(field: str, value, *, allowed=None) -> str:
    """A non-empty TOML string, one of ``allowed`` when given."""
    if not isinstance(value, str) or not value:
        raise ValidationError(field, f"expected a non-empty string, got {_type_name(value)} {value!r}")
    if allowed is not None and value not in allowed:
        raise ValidationError(field, f"expected one of {sorted(allowed)}, got {value!r}")
    return value


def toml_array(field: str, value, shape) -> np.ndarray:
    """A nested TOML array of numbers of ``shape`` (e.g. ``(3,)`` or ``(3, 3)``), finite."""
    def walk(v, depth, path):
        if depth == len(shape):
            toml_number(field + path, v)
            return
        if not isinstance(v, (list, tuple)):
            raise ValidationError(field, f"expected an array of shape {tuple(shape)}, got {_type_name(v)} {v!r}")
        if shape[depth] is not None and len(v) != shape[depth]:
            raise ValidationError(field, f"expected an array of shape {tuple(shape)}, got {len(v)} entries at depth {depth}")
        for i, x in enumerate(v):
            walk(x, depth + 1, f"{path}[{i}]")
    walk(value, 0, "")
    return as_array(field, value, shape)


@contextlib.contextmanager
def within(where: str):
    """Re-raise a :class:`ValidationError` raised inside with ``where.`` in front of its field.

    ``where`` is the full path of the table being built (``hardware.actuators[E1-pitch].overrides``),
    so an error of a dataclass that knows only its own field name (``K_ac``) names the full path.
    A field that already starts with ``where`` is left as it is.
    """
    try:
        yield
    except ValidationError as exc:
        if exc.field == where or exc.field.startswith(where + ".") or exc.field.startswith(where + "["):
            raise
        raise ValidationError(f"{where}.{exc.field}", exc.message) from exc


def matrix_3x3_psd(field: str, value) -> np.ndarray:
    """A finite, symmetric, positive semidefinite 3x3 matrix (gimbal stiffness or damping).

    Symmetry and the eigenvalue bound are relative to the largest entry (``rtol = 1e-9``)."""
    mat = as_array(field, value, (3, 3))
    positive_semidefinite(field, mat)
    return mat
