"""Measured piston transfer functions ``x_a / i_c`` (m/A): the file formats ``masv correlate`` reads.

CSV (any text table)
--------------------
* **Encoding**: UTF-8 (with or without the byte-order mark Excel writes), UTF-16 with its BOM,
  otherwise Windows-1252 / Latin-1 (``°``, ``µ`` in a header).  A file with bytes no text has (a
  binary file, a spreadsheet saved as ``.xlsx``) is refused.
* **Layout**: lines starting with ``#`` are comments; the first other line is the header; the
  delimiter is ``,``, ``;`` or a tab (the one in the header); blanks around cells and blank lines are
  ignored; columns not named below are ignored.
* **Header**: a name, optionally with its unit in brackets, ``magnitude [in/mA]``.  Case, spaces
  and hyphens do not matter (``Freq Hz`` is ``freq_hz``).  The names (aliases in parentheses):

  ============== ================================================================================
  frequency      ``freq_hz`` (``frequency_hz``, ``f_hz``), or ``freq``/``frequency``/``f`` with its
                 unit in brackets: ``Hz``, ``kHz``, ``1/s`` or ``rad/s`` (an angular frequency)
  magnitude      ``magnitude`` (``mag``, ``abs``): linear, > 0, in m/A unless a unit is stated
  magnitude, dB  ``magnitude_db`` (``mag_db``, ``db``), or ``magnitude [dB]``: ``20 log10`` of
                 the magnitude in m/A, or in the unit stated: ``magnitude_db [in/mA]`` or
                 ``magnitude [dB re 1 in/mA]`` is dB re 1 in/mA
  phase          ``phase_deg`` or ``phase_rad``, or ``phase [deg]`` / ``phase [rad]`` (``°``)
  complex        ``real`` and ``imag`` (``re``, ``im``), in m/A unless a unit is stated
  ============== ================================================================================

  The unit of the magnitude or the real and imaginary parts is any displacement per current that
  ``pint`` knows (``m/A``, ``mm/A``, ``µm/mA``, ``in/mA``), in the column's brackets or for every
  column in a comment line ``# units: in/mA``.  A frequency or phase column without a stated unit
  is refused (the unit decides the answer and cannot be guessed), and so is a linear magnitude
  with a negative value: it is dB (name the column ``magnitude_db``).

UFF (``.uff``/``.unv``, or any file whose first line is ``-1``)
---------------------------------------------------------------
The first dataset of type 58 (``pyuff``), complex, abscissa in Hz (or rad/s); the ordinate's
and its denominator's unit labels (``in`` / ``mA``) are converted to m/A with ``pint``; a file
without unit labels is read as m/A and says so in :attr:`Measured.notes`.

Every reader returns a :class:`Measured` or raises :class:`masv.validation.ValidationError` naming
the file and the column (``m.csv:magnitude``) and what was expected; nothing else escapes.
"""
from __future__ import annotations

import csv
import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from masv.validation import ValidationError

from .measured_units import SI_UNIT, db_reference, freq_factor, phase_factor, transfer_factor

#: Largest measured file read (bytes): a transfer function of a million lines is about 60 MB.
MAX_FILE_BYTES = 100_000_000
#: dB values beyond this magnitude are refused (10**(400/20) overflows nothing, but is no transfer).
MAX_ABS_DB = 400.0
_ALIASES = {
    "freq_hz": ("freq", "Hz"), "frequency_hz": ("freq", "Hz"), "f_hz": ("freq", "Hz"),
    "freq": ("freq", None), "frequency": ("freq", None), "f": ("freq", None),
    "magnitude": ("mag", None), "mag": ("mag", None), "abs": ("mag", None),
    "magnitude_db": ("mag_db", None), "mag_db": ("mag_db", None), "db": ("mag_db", None),
    "phase_deg": ("phase", "deg"), "phase_rad": ("phase", "rad"), "phase": ("phase", None),
    "real": ("real", None), "re": ("real", None), "imag": ("imag", None), "im": ("imag", None),
}


@dataclass(frozen=True)
class Measured:
    """A measured ``x_a / i_c``: frequencies (Hz, increasing), complex ``H`` (m/A).

    ``form`` says how the file gave it ("magnitude", "magnitude_db", "real/imag", "uff");
    ``raw`` holds the columns as written (before any unit conversion), for the checks that ask
    whether a column means what its name says; ``notes`` what the reader assumed."""

    freq_hz: np.ndarray
    H: np.ndarray
    source: str = ""
    form: str = ""
    raw: dict = field(default_factory=dict, compare=False)
    notes: tuple = ()
    columns: dict = field(default_factory=dict, compare=False)     # role -> (column name as written, unit)


# -- text -------------------------------------------------------------------------------------

def decode(data: bytes, source: str) -> str:
    """The text of ``data``: BOM-marked UTF-8/UTF-16, else UTF-8, else Windows-1252/Latin-1; a
    file with control bytes no text file has is refused."""
    if data.startswith(b"\xef\xbb\xbf"):
        enc = "utf-8-sig"
    elif data.startswith((b"\xff\xfe", b"\xfe\xff")):
        enc = "utf-16"
    else:
        enc = "utf-8"
    try:
        text = data.decode(enc)
    except UnicodeDecodeError:
        if enc != "utf-8":
            raise ValidationError(source, f"starts with a {enc.upper()} byte-order mark but is not valid {enc.upper()}") from None
        try:
            text = data.decode("cp1252")
        except UnicodeDecodeError:
            text = data.decode("latin-1")
    bad = _CONTROL.search(text)
    if bad:
        raise ValidationError(source, f"is not a text file (control byte {ord(bad.group()):#04x}); expected a CSV "
                                      "text table (UTF-8, UTF-16 with BOM or Latin-1) or a UFF file")
    return text


#: Characters no text table holds (C0 and C1 controls other than tab, line and form feeds).
_CONTROL = re.compile("[\x00-\x08\x0e-\x1f\x7f-\x9f]")


def _name_and_unit(cell: str) -> tuple[str, str | None]:
    """``"Magnitude [in/mA]"`` -> ``("magnitude", "in/mA")``; names lower-case, blanks and hyphens
    as underscores."""
    cell = cell.strip().strip('"').strip()
    m = re.fullmatch(r"(.*?)\s*[\[(]\s*(.*?)\s*[\])]", cell)
    name, unit = (m.group(1), m.group(2)) if m else (cell, None)
    name = re.sub(r"[\s\-]+", "_", name.strip().lower())
    return name, (unit or None)


def _roles(header: list[str], source: str):
    """Map each recognised header cell to (role, column index, name as written, unit)."""
    roles = {}
    for j, cell in enumerate(header):
        name, unit = _name_and_unit(cell)
        if name not in _ALIASES:
            continue
        role, implied = _ALIASES[name]
        if role == "mag":
            is_db, ref = db_reference(unit)
            role, unit = ("mag_db", ref) if is_db else ("mag", unit)
        elif role == "mag_db":
            unit = db_reference(unit)[1]
        if role in roles:
            raise ValidationError(f"{source}:{cell.strip()}", f"a second {role} column (the first is "
                                                              f"{roles[role][1]!r}); expected one")
        if implied is not None and unit is not None and role in ("freq", "phase") \
                and unit.strip().lower() != implied.lower():
            raise ValidationError(f"{source}:{cell.strip()}", f"the name says {implied}, the brackets {unit!r}; "
                                                              "state the unit once")
        roles[role] = (j, cell.strip(), implied if implied is not None else unit)
    return roles


def _numbers(rows, j: int, column: str, source: str, lines) -> np.ndarray:
    out = np.empty(len(rows))
    for k, row in enumerate(rows):
        text = row[j].strip() if j < len(row) else ""
        try:
            out[k] = float(text)
        except ValueError:
            hint = " (a decimal comma? write 1.5, not 1,5)" if re.fullmatch(r"[-+]?\d+,\d*", text) else ""
            raise ValidationError(f"{source}:{column}", f"line {lines[k]}: expected a number, got {text[:40]!r}{hint}") from None
    if not np.all(np.isfinite(out)):
        k = int(np.flatnonzero(~np.isfinite(out))[0])
        raise ValidationError(f"{source}:{column}", f"line {lines[k]}: expected a finite number, got {out[k]!r}")
    return out


def _table(text: str, source: str):
    """(header cells, data rows, their line numbers, the unit of a ``# units:`` line)."""
    units, header, rows, lines = None, None, [], []
    for no, line in enumerate(text.splitlines(), start=1):
        s = line.strip()
        if not s:
            continue
        if s.startswith("#"):
            m = re.fullmatch(r"#\s*units?\s*[:=]\s*(.+)", s, flags=re.IGNORECASE)
            if m:
                units = m.group(1).strip()
            continue
        if header is None:
            delim = ";" if ";" in s and "," not in s else ("\t" if "\t" in s and "," not in s else ",")
            header = _split(s, delim, source, no)
            continue
        rows.append(_split(s, delim, source, no))
        lines.append(no)
    if header is None:
        raise ValidationError(source, "no header row; expected e.g. 'freq_hz,magnitude,phase_deg' and data rows")
    return header, rows, lines, units


def _split(line: str, delim: str, source: str, no: int) -> list[str]:
    try:
        return next(csv.reader([line], delimiter=delim, skipinitialspace=True))
    except (csv.Error, StopIteration) as exc:
        raise ValidationError(source, f"line {no}: not a CSV row ({exc})") from None


def parse_csv_text(text: str, source: str = "measured") -> Measured:
    """A :class:`Measured` from CSV text (module docstring)."""
    header, rows, lines, file_unit = _table(text, source)
    roles = _roles(header, source)
    have = ", ".join(repr(h.strip()) for h in header)
    if "freq" not in roles:
        raise ValidationError(f"{source}:freq_hz", f"missing frequency column; expected freq_hz (or "
                                                   f"'frequency [Hz]'), have {have}")
    if len(rows) < 3:
        raise ValidationError(source, f"{len(rows)} data rows; expected at least 3")
    j, col, unit = roles["freq"]
    if unit is None:
        raise ValidationError(f"{source}:{col}", "frequency without a unit; name the column freq_hz or state it, "
                                                 "'frequency [Hz]' (or [rad/s])")
    raw = {col: _numbers(rows, j, col, source, lines)}
    with np.errstate(over="ignore"):
        f = raw[col] * freq_factor(unit, f"{source}:{col}")
    polar = [r for r in ("mag", "mag_db") if r in roles]
    cart = [r for r in ("real", "imag") if r in roles]
    if len(polar) > 1 or (polar and cart):
        raise ValidationError(f"{source}:columns", f"more than one form of the transfer ({have}); expected one "
                                                   "magnitude (linear or dB) with a phase, or real and imag")
    notes = []
    if polar:
        H, form = _polar(roles, polar[0], rows, lines, raw, file_unit, source, notes)
    elif len(cart) == 2:
        H, form = _cartesian(roles, rows, lines, raw, file_unit, source, notes), "real/imag"
    else:
        raise ValidationError(f"{source}:columns", f"expected magnitude (or magnitude_db) and phase_deg, or real and "
                                                   f"imag columns; have {have}")
    return checked(Measured(f, H, source, form, raw, tuple(notes), {r: (v[1], v[2]) for r, v in roles.items()}))


def _unit_of(col_unit, file_unit, where, notes) -> float:
    unit = col_unit or file_unit
    if unit is None:
        notes.append(f"{where.rsplit(':', 1)[-1]}: no unit stated; read as {SI_UNIT}")
        return 1.0
    return transfer_factor(unit, where)


def _polar(roles, which, rows, lines, raw, file_unit, source, notes):
    j, col, unit = roles[which]
    where = f"{source}:{col}"
    v = _numbers(rows, j, col, source, lines)
    raw[col] = v
    factor = _unit_of(unit, file_unit, where, notes)
    if which == "mag":
        if np.any(v < 0):
            raise ValidationError(where, f"negative values (smallest {v.min():.4g}): a linear magnitude is positive; "
                                         "if the column holds dB, name it magnitude_db")
        if np.any(v == 0):
            raise ValidationError(where, "a zero magnitude: a linear magnitude is positive (a measured transfer is "
                                         "never exactly zero); if the column holds dB, name it magnitude_db")
        with np.errstate(over="ignore"):
            mag = v * factor
    else:
        if np.any(np.abs(v) > MAX_ABS_DB):
            raise ValidationError(where, f"values up to {np.abs(v).max():.4g} dB; expected dB of a transfer "
                                         f"(|dB| <= {MAX_ABS_DB:g})")
        mag = 10.0 ** (v / 20.0) * factor
    if "phase" not in roles:
        raise ValidationError(f"{source}:phase_deg", "a magnitude without a phase; expected a phase_deg or "
                                                     "phase_rad column")
    jp, pcol, punit = roles["phase"]
    if punit is None:
        raise ValidationError(f"{source}:{pcol}", "phase without a unit; name the column phase_deg or phase_rad, "
                                                  "or state it, 'phase [deg]'")
    p = _numbers(rows, jp, pcol, source, lines)
    raw[pcol] = p
    with np.errstate(over="ignore", invalid="ignore"):
        H = mag * np.exp(1j * (p * phase_factor(punit, f"{source}:{pcol}")))
    return H, "magnitude" if which == "mag" else "magnitude_db"


def _cartesian(roles, rows, lines, raw, file_unit, source, notes):
    parts = []
    for r in ("real", "imag"):
        j, col, unit = roles[r]
        v = _numbers(rows, j, col, source, lines)
        raw[col] = v
        factor = _unit_of(unit, file_unit, f"{source}:{col}", notes)
        with np.errstate(over="ignore", invalid="ignore"):
            parts.append(v * factor)
    return parts[0] + 1j * parts[1]


def checked(m: Measured) -> Measured:
    """Refuse what no measured transfer can be: fewer than 3 points, frequencies not positive and
    increasing, a non-finite or zero ``H``."""
    f, H = np.asarray(m.freq_hz, float), np.asarray(m.H, complex)
    col = m.columns.get("freq", ("freq_hz",))[0]
    if f.size < 3:
        raise ValidationError(m.source, f"{f.size} data rows; expected at least 3")
    if np.any(~np.isfinite(f)) or np.any(f <= 0):
        raise ValidationError(f"{m.source}:{col}", f"expected finite positive frequencies, got {float(np.min(f)):.4g} .. "
                                                   f"{float(np.max(f)):.4g} Hz")
    d = np.diff(f)
    if np.any(d <= 0):
        k = int(np.flatnonzero(d <= 0)[0])
        raise ValidationError(f"{m.source}:{col}", f"expected increasing frequencies without repeats; "
                                                   f"{f[k]:.6g} Hz is followed by {f[k + 1]:.6g} Hz")
    if np.any(~np.isfinite(H)) or np.any(H == 0):
        raise ValidationError(f"{m.source}:H", "expected finite, non-zero transfer values")
    return m


# -- files ------------------------------------------------------------------------------------

def read_csv(path) -> Measured:
    """A CSV text table (module docstring)."""
    path = Path(path)
    return parse_csv_text(decode(_read_bytes(path), str(path)), str(path))


def _read_bytes(path: Path) -> bytes:
    try:
        size = path.stat().st_size
        if size > MAX_FILE_BYTES:
            raise ValidationError(str(path), f"{size / 1e6:,.0f} MB; expected a measured transfer function of at most "
                                             f"{MAX_FILE_BYTES / 1e6:,.0f} MB")
        return path.read_bytes()
    except OSError as exc:
        raise ValidationError("--measured", f"cannot read {path}: {exc.strerror or exc}") from None


def _label(s: dict, key: str) -> str:
    v = str(s.get(key, "") or "").strip()
    return "" if v.upper() == "NONE" else v


def read_uff(path) -> Measured:
    """The first type-58 dataset of a universal file (``pyuff``), in its stated units."""
    import pyuff

    path = Path(path)
    src = str(path)
    try:
        sets = pyuff.UFF(src).read_sets()
    except Exception as exc:  # noqa: BLE001 - pyuff raises bare exceptions on malformed files
        raise ValidationError(src, f"not a readable universal file ({type(exc).__name__}: {str(exc)[:80]})") from None
    sets = sets if isinstance(sets, list) else [sets]
    frf = [s for s in sets if isinstance(s, dict) and s.get("type") == 58]
    if not frf:
        raise ValidationError(src, "no type-58 dataset (a function at nodal DOF); expected the transfer x_a / i_c")
    s = frf[0]
    notes = [f"the file holds {len(frf)} type-58 datasets; the first ({_label(s, 'id1') or 'no name'}) is used"] \
        if len(frf) > 1 else []
    data = np.asarray(s.get("data", []))
    if not np.iscomplexobj(data):
        raise ValidationError(f"{src}:ord_data_type", f"real-valued data (type {s.get('ord_data_type')}); expected "
                                                      "a complex transfer function (types 5 or 6)")
    num, den = _label(s, "ordinate_axis_units_lab"), _label(s, "orddenom_axis_units_lab")
    if not num and not den:
        factor = 1.0
        notes.append("the file states no ordinate units; read as m/A")
    else:
        factor = transfer_factor(f"({num or 'm'})/({den or 'A'})", f"{src}:ordinate_axis_units_lab")
    xunit = _label(s, "abscissa_axis_units_lab") or "Hz"
    x = np.asarray(s.get("x", []), float) * freq_factor(xunit, f"{src}:abscissa_axis_units_lab")
    with np.errstate(over="ignore", invalid="ignore"):
        H = data.astype(complex) * factor
    m = Measured(x, H, src, "uff", {"x": x, "data": data}, tuple(notes),
                 {"freq": ("abscissa", xunit)})
    return checked(m)


def write_uff(path, m: Measured, unit: tuple[str, str] = ("m", "A"), factor: float = 1.0) -> None:
    """Write ``m`` as one UFF type-58 frequency-response set (complex, abscissa Hz), the ordinate
    divided by ``factor`` and labelled ``unit`` (numerator, denominator)."""
    import pyuff

    ds = pyuff.prepare_58(binary=0, func_type=4, rsp_node=1, rsp_dir=1, ref_node=1, ref_dir=1,
                          data=np.asarray(m.H, complex) / factor, x=np.asarray(m.freq_hz, float), id1="x_a / i_c",
                          abscissa_spec_data_type=18, ordinate_spec_data_type=8, orddenom_spec_data_type=0,
                          ord_data_type=6, abscissa_spacing=0, abscissa_axis_units_lab="Hz",
                          ordinate_axis_units_lab=unit[0], orddenom_axis_units_lab=unit[1])
    pyuff.UFF(str(path)).write_sets([ds], mode="overwrite")


def _is_uff(path: Path) -> bool:
    if path.suffix.lower() in (".uff", ".unv"):
        return True
    try:
        with open(path, "rb") as fh:
            head = fh.read(200)
    except OSError:
        return False
    first = next((ln for ln in head.splitlines() if ln.strip()), b"")
    return first.strip() == b"-1"


def read_measured(path) -> Measured:
    """The measured file at ``path``: UFF by its suffix or first line, else CSV (module docstring)."""
    p = Path(path)
    if p.is_dir():
        raise ValidationError("--measured", f"{p} is a directory; expected a CSV or UFF file")
    if not p.is_file():
        raise ValidationError("--measured", f"no such file {p}")
    return read_uff(p) if _is_uff(p) else read_csv(p)
