"""Units of measured transfer functions: ``x_a / i_c`` to m/A with ``pint``, frequencies to Hz,
phases to radians, and the reference unit of a dB column (:mod:`verification.measured`).

Every function raises :class:`masv.validation.ValidationError` naming ``where`` (the file and
column) for a unit it cannot convert; nothing else escapes ``pint``'s parser.
"""
from __future__ import annotations

import math
import re

from masv.validation import ValidationError

SI_UNIT = "m/A"

#: Frequency units accepted (factor to Hz); ``rad/s`` is an angular frequency.  A whitelist, not
#: ``pint``: pint takes the radian as dimensionless, so it would read 1 rad/s as 1 Hz.
FREQ_UNITS = {"hz": 1.0, "khz": 1e3, "1/s": 1.0, "s^-1": 1.0, "rad/s": 1.0 / (2 * math.pi)}
_DEG, _RAD = ("deg", "degree", "degrees", "°"), ("rad", "radian", "radians")


def transfer_factor(unit: str, where: str) -> float:
    """The factor from ``unit`` (a displacement per current, ``in/mA``) to m/A, with ``pint``."""
    import pint

    if re.match(r"(?i)\s*db\b", unit):
        raise ValidationError(where, f"unit {unit!r} is a level, not the unit of a linear column; name the column "
                                     "magnitude_db, or 'magnitude [dB re 1 in/mA]'")
    if len(unit) > 60 or not _UNIT_TEXT.fullmatch(unit) or _bad_power(unit):
        raise ValidationError(where, f"unit {unit[:60]!r} is not a unit: expected e.g. m/A, mm/A, um/mA or in/mA "
                                     "(letters, /, * and single-digit powers)")
    try:
        q = _registry().Quantity(1.0, unit)
        factor = float(q.to(SI_UNIT).magnitude)
    except pint.DimensionalityError:
        raise ValidationError(where, f"unit {unit!r} is not a displacement per current; expected e.g. m/A, mm/A, "
                                     "um/mA or in/mA for x_a / i_c") from None
    except Exception as exc:    # noqa: BLE001 - pint's parser raises many types on a bad string
        raise ValidationError(where, f"unknown unit {unit!r} ({type(exc).__name__}); expected e.g. m/A, mm/A or in/mA") from None
    if not (math.isfinite(factor) and factor > 0):
        raise ValidationError(where, f"unit {unit!r} gives the factor {factor!r} to m/A; expected a positive one")
    return factor


_UNIT_TEXT = re.compile(r"[A-Za-zµμ°Ω/*^().\s\-+0-9]+")
_POWER = re.compile(r"\*\*|\^")


def _bad_power(unit: str) -> bool:
    """A power that is not one digit (``m**99``, ``9**9**9``: pint would compute it for ever)."""
    for m in _POWER.finditer(unit):
        rest = unit[m.end():]
        e = re.match(r"\s*[-+]?\d(?![\d.])", rest)
        if e is None or _POWER.match(rest[e.end():].lstrip()):
            return True
    return False


_REGISTRY = []


def _registry():
    """One ``pint`` registry for the process (building one takes half a second)."""
    if not _REGISTRY:
        import pint
        _REGISTRY.append(pint.UnitRegistry())
    return _REGISTRY[0]


def freq_factor(unit: str, where: str) -> float:
    f = FREQ_UNITS.get(unit.strip().lower().replace(" ", ""))
    if f is None:
        raise ValidationError(where, f"frequency unit {unit!r}: expected Hz, kHz, 1/s or rad/s")
    return f


def phase_factor(unit: str, where: str) -> float:
    u = unit.strip().lower()
    if u in _DEG:
        return math.pi / 180
    if u in _RAD:
        return 1.0
    raise ValidationError(where, f"phase unit {unit!r}: expected deg or rad")


def db_reference(unit: str | None) -> tuple[bool, str | None]:
    """``"dB re 1 in/mA"`` -> ``(True, "in/mA")``; ``"in/mA"`` -> ``(False, "in/mA")``."""
    if unit is None:
        return False, None
    m = re.fullmatch(r"(?i)db(?:\s*(?:re\.?)?\s*(?:1\s*)?(.+))?", unit.strip())
    if m is None:
        return False, unit
    return True, (m.group(1).strip() if m.group(1) else None)
