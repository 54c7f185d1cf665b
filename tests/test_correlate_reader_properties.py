"""Property-based tests of the measured-data reader (verification.measured).

* Any valid table (any of the documented header spellings, delimiters, encodings, forms and
  units) reads back the values written, converted by the documented factor.
* Any garbage (bytes, text, tables of bad cells) is either read or refused with a
  ValidationError, never another exception.
"""
from __future__ import annotations

import math
import tempfile
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from masv.validation import ValidationError
from verification import measured as M

SETTINGS = settings(max_examples=200, deadline=None, suppress_health_check=[HealthCheck.too_slow])

FREQ_NAMES = ["freq_hz", "frequency_hz", "f_hz", "frequency [Hz]", "Freq (Hz)", "FREQ HZ"]
PHASE_NAMES = [("phase_deg", True), ("Phase [deg]", True), ("phase (°)", True), ("phase_rad", False),
               ("PHASE [rad]", False)]
#: (unit in brackets, factor to m/A): 1 in = 0.0254 m, 1 mA = 1e-3 A
UNITS = [("", 1.0), (" [m/A]", 1.0), (" [in/mA]", 25.4), (" [mm/A]", 1e-3), (" [µm/mA]", 1e-3)]
ENCODINGS = ["utf-8", "utf-8-sig", "utf-16", "latin-1"]


def _case(s: str, flip: list) -> str:
    return "".join(c.upper() if f else c for c, f in zip(s, flip + [False] * len(s)))


@st.composite
def valid_tables(draw):
    freq = sorted(draw(st.lists(st.floats(1e-3, 1e5), min_size=3, max_size=30, unique=True)))
    n = len(freq)
    mag = draw(st.lists(st.floats(1e-9, 1e6), min_size=n, max_size=n))
    ph = draw(st.lists(st.floats(-1e4, 1e4), min_size=n, max_size=n))
    form = draw(st.sampled_from(["magnitude", "magnitude_db", "real/imag"]))
    unit, factor = draw(st.sampled_from(UNITS))
    fname = draw(st.sampled_from(FREQ_NAMES))
    pname, deg = draw(st.sampled_from(PHASE_NAMES))
    sep = draw(st.sampled_from([",", ";", "\t"]))
    pad = draw(st.sampled_from(["", " ", "  "]))
    flip = draw(st.lists(st.booleans(), max_size=8))
    p_rad = [math.radians(p) if deg else p for p in ph]
    if form == "magnitude":
        cols = ["magnitude", unit, pname]
        cells = [[repr(m), repr(p)] for m, p in zip(mag, ph)]
        H = [m * complex(math.cos(r), math.sin(r)) for m, r in zip(mag, p_rad)]
    elif form == "magnitude_db":
        cols = ["magnitude_db", unit, pname]
        db = [20 * math.log10(m) for m in mag]
        cells = [[repr(d), repr(p)] for d, p in zip(db, ph)]
        H = [10 ** (d / 20) * complex(math.cos(r), math.sin(r)) for d, r in zip(db, p_rad)]
    else:
        z = [m * complex(math.cos(r), math.sin(r)) for m, r in zip(mag, p_rad)]
        cols = ["real", unit, "imag", unit]
        cells = [[repr(h.real), repr(h.imag)] for h in z]
        H = [complex(float(repr(h.real)), float(repr(h.imag))) for h in z]
    # names in any case (a unit's case is its meaning: M/A is mega-metre per ampere)
    names = [_case(fname, flip)] + [_case(cols[0], flip) + cols[1]] + \
        ([_case(cols[2], flip)] if len(cols) == 3 else [_case(cols[2], flip) + cols[3]])
    header = (sep + pad).join(names)
    lines = [header] + [(sep + pad).join([repr(f)] + c) for f, c in zip(freq, cells)]
    if unit and draw(st.booleans()):                  # the unit once, in a comment line, instead
        lines = [f"# units: {unit.strip()[1:-1]}", lines[0].replace(unit, "")] + lines[1:]
    text = draw(st.sampled_from(["", "# a comment\n", "\n"])) + "\n".join(lines) + draw(st.sampled_from(["", "\n", "\n\n"]))
    return text, draw(st.sampled_from(ENCODINGS)), np.array(freq), np.array(H) * factor


def _read_bytes(data: bytes, name: str = "m.csv"):
    with tempfile.TemporaryDirectory() as d:
        p = Path(d) / name
        p.write_bytes(data)
        return M.read_measured(p)


@SETTINGS
@given(valid_tables())
def test_any_valid_table_round_trips_its_values(table):
    text, enc, freq, H = table
    m = _read_bytes(text.encode(enc))
    np.testing.assert_array_equal(m.freq_hz, freq)
    np.testing.assert_allclose(m.H, H, rtol=1e-11, atol=1e-300)


def _read_or_refuse(data: bytes, name: str = "m.csv") -> None:
    try:
        m = _read_bytes(data, name)
    except ValidationError:
        return
    assert m.freq_hz.size >= 3 and np.all(np.diff(m.freq_hz) > 0) and np.all(np.isfinite(m.H))


@SETTINGS
@given(st.binary(max_size=400))
def test_any_bytes_are_read_or_refused(data):
    _read_or_refuse(data)


@SETTINGS
@given(st.text(max_size=300))
def test_any_text_is_read_or_refused(text):
    _read_or_refuse(text.encode("utf-8"))


HEADER_TOKENS = ["freq_hz", "frequency [kHz]", "f [rad/s]", "freq [furlong]", "magnitude", "magnitude [in/mA]",
                 "magnitude [dB re 1 mm/A]", "magnitude [", "mag [m/A)", "magnitude_db", "phase_deg", "phase [rad]",
                 "phase", "real", "imag [m**2/A]", "im [9**9**9]", "re [1/0]", "", '"', "x", "magnitude [N]"]
CELL_TOKENS = ["1", "2.5", "-1", "0", "1e999", "-1e999", "nan", "inf", "1e-400", "1,5", "", "abc", '"', "3", "1e308",
               "-400", "401", "1_000", " 7 ", "0x10", "1e5"]


@st.composite
def bad_tables(draw):
    sep = draw(st.sampled_from([",", ";", "\t"]))
    header = sep.join(draw(st.lists(st.sampled_from(HEADER_TOKENS), min_size=1, max_size=5)))
    rows = draw(st.lists(st.lists(st.sampled_from(CELL_TOKENS), min_size=0, max_size=5), max_size=8))
    prefix = draw(st.sampled_from(["", "# units: in/mA\n", "# units: dB\n", "# unit = m/s\n"]))
    text = prefix + header + "\n" + "\n".join(sep.join(r) for r in rows)
    return text.encode(draw(st.sampled_from(ENCODINGS)))


@SETTINGS
@given(bad_tables())
def test_any_table_of_bad_cells_is_read_or_refused(data):
    _read_or_refuse(data)


@settings(max_examples=60, deadline=None)
@given(st.binary(max_size=300))
def test_any_uff_named_file_is_read_or_refused(data):
    _read_or_refuse(b"    -1\n    58\n" + data, name="m.uff")


@pytest.mark.slow
@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.one_of(bad_tables(), valid_tables().map(lambda t: t[0].encode(t[1]))), st.sampled_from([[], ["--f-min", "2"], ["--f-max", "1e9"], ["--f-min", "-3"],
                                      ["--fit", "K_L,J_n"], ["--fit", "gimbal_damping"]]))
def test_the_command_on_any_table_exits_0_1_or_2_never_3(data, extra):
    """The whole command on garbage and on valid tables of random values: a fit (0 or 1) or a
    refusal (2), never an internal error."""
    import contextlib
    import io

    from verification.cli import main

    with tempfile.TemporaryDirectory() as d:
        p = Path(d) / "m.csv"
        p.write_bytes(data)
        argv = ["correlate", "--case", "rs25-simplex", "--measured", str(p), "--fit", "K_L", "--out",
                str(Path(d) / "o"), *extra]
        err = io.StringIO()
        with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
            rc = main(argv)
    assert rc in (0, 1, 2), err.getvalue()
    assert "internal error" not in err.getvalue()
