"""`masv correlate`: every option and data variant refused (exit 2, the option or column named)
before the fit, and what the measured-data reader accepts (encodings, header variants, units).

The table rows run the command line with the fit (and, for FEM cases, the model build) replaced by
a function that fails the test if reached: a refusal must come before that work.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from verification import correlate as C
from verification import measured as M
from verification.cases import load_case
from verification.cli import main

SIMPLEX = load_case("rs25-simplex")
K_L_TRUE = 4.2e7          # N/m; the case's nominal K_L is 5.70e7 N/m
FREQ = np.geomspace(1.0, 40.0, 120)


def simplex_H(freq=FREQ, noise=0.02, seed=1, **values):
    """``x_a / i_c`` (m/A) of the simplex model with ``values``, with seeded relative complex noise."""
    H = C.simplex_target(*SIMPLEX.simplex).response(freq, values or {"K_L": K_L_TRUE})
    rng = np.random.default_rng(seed)
    return H * (1 + noise * (rng.standard_normal(freq.size) + 1j * rng.standard_normal(freq.size)))


def csv_text(freq, H, form="magnitude", header=None, scale=1.0, phase="deg", sep=","):
    """A CSV table of ``H / scale`` as ``form`` ("magnitude", "magnitude_db", "real/imag")."""
    rows = []
    for f, h in zip(freq, np.asarray(H) / scale):
        p = math.degrees(np.angle(h)) if phase == "deg" else float(np.angle(h))
        if form == "magnitude":
            cells = [float(f), float(abs(h)), p]
        elif form == "magnitude_db":
            cells = [float(f), 20 * math.log10(abs(h)), p]
        else:
            cells = [float(f), float(h.real), float(h.imag)]
        rows.append(sep.join(repr(c) for c in cells))
    if header is None:
        header = {"magnitude": f"freq_hz,magnitude,phase_{phase}", "magnitude_db": f"freq_hz,magnitude_db,phase_{phase}",
                  "real/imag": "freq_hz,real,imag"}[form]
    return header + "\n" + "\n".join(rows) + "\n"


GOOD = csv_text(FREQ, simplex_H())


@pytest.fixture
def no_work(monkeypatch):
    """The fit and the FEM build fail the test if reached."""
    def reached(*a, **k):
        raise AssertionError("the fit or the model build ran before the refusal")
    monkeypatch.setattr(C, "fit_target", reached)
    monkeypatch.setattr("verification.cli._formulations", reached)


def run(tmp_path, capsys, argv, data=GOOD, name="m.csv"):
    p = tmp_path / name
    if isinstance(data, bytes):
        p.write_bytes(data)
    else:
        p.write_text(data, encoding="utf-8")
    argv = [a.replace("{m}", str(p)).replace("{tmp}", str(tmp_path)) for a in argv]
    rc = main(["correlate", *argv])
    return rc, capsys.readouterr()


BASE = ["--case", "rs25-simplex", "--measured", "{m}", "--fit", "K_L", "--out", "{tmp}/o"]
FEM = ["--case", "single-engine", "--measured", "{m}", "--fit", "K_L_scale", "--out", "{tmp}/o"]
H = simplex_H()
um_db = csv_text(FREQ, H, "magnitude_db", "freq_hz,magnitude [um/A],phase_deg", scale=1e-6)


@pytest.mark.parametrize("argv, data, phrase", [
    # options
    (BASE + ["--f-min", "-3"], GOOD, "--f-min"),
    (BASE + ["--f-min", "0"], GOOD, "--f-min"),
    (BASE + ["--f-min", "nan"], GOOD, "--f-min"),
    (BASE + ["--f-max", "inf"], GOOD, "--f-max"),
    (BASE + ["--f-min", "10", "--f-max", "5"], GOOD, "--f-max"),
    (BASE + ["--f-min", "1000"], GOOD, "--f-min/--f-max"),
    (BASE + ["--f-min", "10", "--f-max", "10.2"], GOOD, "need at least"),
    (BASE, csv_text(np.geomspace(1, 40, 100_001), np.ones(100_001)), "at most 100,000"),
    (BASE[:4] + ["--fit", "", "--out", "{tmp}/o"], GOOD, "--fit"),
    (BASE[:4] + ["--fit", "K_L,K_L", "--out", "{tmp}/o"], GOOD, "repeated"),
    (BASE[:4] + ["--fit", "K_L,K_L_scale", "--out", "{tmp}/o"], GOOD, "same parameter"),
    (BASE[:4] + ["--fit", "bearing_stiffness", "--out", "{tmp}/o"], GOOD, "'bearing_stiffness'"),
    (BASE[:4] + ["--fit", "k_l", "--out", "{tmp}/o"], GOOD, "did you mean 'K_L'"),
    (FEM[:4] + ["--fit", "bearing_stifness", "--out", "{tmp}/o"], GOOD, "did you mean 'bearing_stiffness'"),
    (FEM[:4] + ["--fit", "K_L", "--out", "{tmp}/o"], GOOD, "--fit"),
    (FEM + ["--actuator", "E9"], GOOD, "--actuator"),
    (BASE + ["--actuator", "E1-pitch"], GOOD, "--actuator"),
    (BASE + ["--case", "single-engine"], GOOD, "--case"),
    (["--case", "no-such-case"] + BASE[2:], GOOD, "no-such-case"),
    (BASE[:-1] + ["{m}"], GOOD, "--out"),
    (BASE[:-1] + [""], GOOD, "--out"),
    (BASE[:2] + ["--measured", "{tmp}"] + BASE[4:], GOOD, "is a directory"),
    (BASE[:2] + ["--measured", "{tmp}/none.csv"] + BASE[4:], GOOD, "no such file"),
    # data: units and physically impossible values
    (BASE, csv_text(FREQ, H, "magnitude_db").replace("magnitude_db", "magnitude"), "magnitude_db"),
    (BASE, um_db, "look like dB"),
    (BASE, csv_text(FREQ, H, scale=1e12), "not the transfer x_a / i_c"),
    (BASE, csv_text(FREQ, H, "real/imag", scale=1e-15), "not the transfer x_a / i_c"),
    (BASE, GOOD.replace("magnitude", "magnitude [m/s]"), "not a displacement per current"),
    (BASE, GOOD.replace("magnitude", "magnitude [xyz/A]"), "unknown unit"),
    (BASE, GOOD.replace("magnitude", "magnitude [m**99/A]"), "not a unit"),
    (BASE, "# units: N\n" + GOOD, "not a displacement per current"),
    (BASE, GOOD.replace("phase_deg", "phase"), "phase_deg"),
    (BASE, GOOD.replace("phase_deg", "phase [grad]"), "deg or rad"),
    (BASE, GOOD.replace("phase_deg", "phase_deg [rad]"), "state the unit once"),
    (BASE, GOOD.replace("freq_hz", "frequency"), "freq_hz"),
    (BASE, GOOD.replace("freq_hz", "frequency [rpm]"), "Hz, kHz"),
    (BASE, GOOD.replace(",phase_deg", ",coherence"), "phase"),
    (BASE, "freq_hz,magnitude,phase_deg\n1,0.5,-10\n2,0,-20\n3,0.4,-30\n", "zero magnitude"),
    (BASE, "freq_hz,magnitude,phase_deg\n1,0.5,-10\n2,-0.1,-20\n3,0.4,-30\n", "magnitude_db"),
    (BASE, "freq_hz,magnitude,phase_deg\n-1,0.5,-10\n2,0.4,-20\n3,0.4,-30\n", "positive frequencies"),
    (BASE, "freq_hz,magnitude,phase_deg\n1,0.5,-10\n3,0.4,-20\n2,0.4,-30\n", "increasing"),
    (BASE, "freq_hz,magnitude,phase_deg\n1,0.5,-10\n1,0.4,-20\n2,0.4,-30\n", "increasing"),
    (BASE, "freq_hz,magnitude,phase_deg\n1,0.5,-10\n2,nan,-20\n3,0.4,-30\n", "finite"),
    (BASE, "freq_hz,magnitude,phase_deg\n1,0.5,-10\n2,abc,-20\n3,0.4,-30\n", "expected a number"),
    (BASE, "freq_hz;magnitude;phase_deg\n1;0,5;-10\n2;0,4;-20\n3;0,4;-30\n", "decimal comma"),
    (BASE, "freq_hz,magnitude,phase_deg\n1,0.5,-10\n2,0.4\n3,0.4,-30\n", "line 3"),
    (BASE, "freq_hz,magnitude,phase_deg\n1,0.5,-10\n2,0.4,-20\n", "at least 3"),
    (BASE, "", "no header"),
    (BASE, "# only a comment\n\n", "no header"),
    (BASE, "freq_hz,magnitude_db,phase_deg\n1,999,-10\n2,-20,-20\n3,-20,-30\n", "dB"),
    (BASE, GOOD.replace("phase_deg", "phase_deg,real,imag"), "more than one form"),
    (BASE, GOOD.replace("freq_hz,", "freq_hz,f_hz,"), "a second"),
    (BASE, "time_s,volts\n0,1\n1,2\n2,3\n", "missing frequency column"),
    (BASE, b"\x89PNG\r\n\x1a\n\x00\x00\x00\rIHDR\x00\x00", "not a text file"),
    (BASE, b"\xff\xfef\x00r\x00e", "byte-order mark"),
    (BASE, "freq_hz,real,imag\n" + "1,0,0\n2,1,0\n3,1,1\n", "non-zero"),
])
def test_bad_input_is_refused_before_the_fit(tmp_path, capsys, no_work, argv, data, phrase):
    rc, out = run(tmp_path, capsys, argv, data)
    assert rc == 2, out.err
    assert phrase in out.err, out.err
    assert "Traceback" not in out.err and not (tmp_path / "o").exists()


@pytest.mark.parametrize("text, phrase", [
    ("not a universal file\n", "no type-58 dataset"),
    ("    -1\n    58\nrubbish\n    -1\n", "universal file"),
])
def test_bad_uff_is_refused(tmp_path, capsys, no_work, text, phrase):
    rc, out = run(tmp_path, capsys, BASE, text, name="m.uff")
    assert rc == 2 and phrase in out.err, out.err


def test_uff_with_a_unit_that_is_not_a_transfer_is_refused(tmp_path, capsys, no_work):
    p = tmp_path / "m.uff"
    M.write_uff(p, M.Measured(FREQ, H), unit=("m/s", "A"))
    rc, out = run(tmp_path, capsys, BASE, p.read_bytes(), name="m.uff")
    assert rc == 2 and "not a displacement per current" in out.err, out.err


def test_force_refuses_a_users_report_file_before_the_fit(tmp_path, capsys, no_work):
    """--force merges into a folder of the user's, but a file of the user's named like a report
    file is refused before any work, and stays as it was."""
    out = tmp_path / "o"
    out.mkdir()
    (out / "report.html").write_text("my own page")
    rc, res = run(tmp_path, capsys, BASE + ["--force"])
    assert rc == 2 and "--out" in res.err and "not written by masv" in res.err, res.err
    assert (out / "report.html").read_text() == "my own page"
    assert sorted(p.name for p in out.iterdir()) == ["report.html"]


def test_a_users_folder_without_force_is_refused_before_the_fit(tmp_path, capsys, no_work):
    out = tmp_path / "o"
    out.mkdir()
    (out / "notes.txt").write_text("mine")
    rc, res = run(tmp_path, capsys, BASE)
    assert rc == 2 and "--force" in res.err, res.err
    assert (out / "notes.txt").read_text() == "mine"


def test_repeated_case_is_refused(tmp_path, capsys, no_work):
    rc, res = run(tmp_path, capsys, ["--case", "rs25-simplex", "--case", "rs25-simplex"] + BASE[2:])
    assert rc == 2 and "--case" in res.err


def test_bad_number_option_is_a_usage_error(tmp_path, capsys, no_work):
    rc, res = run(tmp_path, capsys, BASE + ["--f-min", "abc"])
    assert rc == 2 and "--f-min" in res.err


# -- what the reader accepts -------------------------------------------------------------------

def _read(tmp_path, data: bytes, name="m.csv"):
    p = tmp_path / name
    p.write_bytes(data)
    return M.read_measured(p)


@pytest.mark.parametrize("encode", [
    lambda t: t.encode("utf-8"),
    lambda t: b"\xef\xbb\xbf" + t.encode("utf-8"),            # Excel's UTF-8 with a byte-order mark
    lambda t: t.encode("utf-16"),                              # with its BOM (little-endian here)
    lambda t: b"\xfe\xff" + t.encode("utf-16-be"),
    lambda t: t.encode("latin-1"),
    lambda t: t.replace("\n", "\r\n").encode("cp1252"),
], ids=["utf8", "utf8-bom", "utf16", "utf16-be", "latin1", "cp1252-crlf"])
def test_encodings(tmp_path, encode):
    """The same table in each encoding reads the same values; the header has a degree sign and a
    micro sign (Latin-1 bytes 0xB0, 0xB5), the magnitude in um/mA (1 um/mA = 1e-3 m/A)."""
    text = csv_text(FREQ, H, header="Frequency [Hz], Magnitude [µm/mA], Phase [°]", scale=1e-3)
    m = _read(tmp_path, encode(text))
    np.testing.assert_allclose(m.freq_hz, FREQ, rtol=1e-15)
    np.testing.assert_allclose(m.H, H, rtol=1e-12)


@pytest.mark.parametrize("header, sep", [
    ("freq_hz, magnitude, phase_deg", ","),
    ("  FREQ_HZ ,Magnitude,  Phase_Deg  ", ","),
    ("frequency_hz;mag;phase_deg", ";"),
    ("f_hz\tabs\tphase-deg", "\t"),
    ('"Freq Hz","Magnitude [m/A]","Phase (deg)"', ","),
    ("frequency (Hz),magnitude,phase [degrees]", ","),
])
def test_header_variants_and_whitespace(tmp_path, header, sep):
    text = csv_text(FREQ, H, header=header, sep=sep).replace(sep, sep + "  ")
    text = "# measured on the rig\n\n" + text.replace("\n", "  \n") + "\n\n"
    m = _read(tmp_path, text.encode())
    np.testing.assert_allclose(m.H, H, rtol=1e-12)


@pytest.mark.parametrize("form, header, scale", [
    ("magnitude", "freq_hz,magnitude [in/mA],phase_deg", 25.4),          # 1 in/mA = 0.0254 m / 1e-3 A
    ("magnitude", "freq_hz,magnitude [mm/A],phase_deg", 1e-3),
    ("magnitude_db", "freq_hz,magnitude_db,phase_deg", 1.0),
    ("magnitude_db", "freq_hz,magnitude [dB],phase_deg", 1.0),
    ("magnitude_db", "freq_hz,magnitude_db [in/mA],phase_deg", 25.4),
    ("magnitude_db", "freq_hz,magnitude [dB re 1 in/mA],phase_deg", 25.4),
    ("real/imag", "freq_hz,real [in/mA],imag [in/mA]", 25.4),
    ("real/imag", "freq [rad/s],re,im", 1.0),
])
def test_stated_units_are_converted(tmp_path, form, header, scale):
    freq = FREQ * (2 * np.pi if "rad/s" in header else 1.0)
    m = _read(tmp_path, csv_text(freq, H, form, header, scale=scale).encode())
    np.testing.assert_allclose(m.freq_hz, FREQ, rtol=1e-14)
    np.testing.assert_allclose(m.H, H, rtol=1e-12)


def test_units_line_applies_to_every_column(tmp_path):
    m = _read(tmp_path, ("# units: in/mA\n" + csv_text(FREQ, H, "real/imag", scale=25.4)).encode())
    np.testing.assert_allclose(m.H, H, rtol=1e-12)


def test_phase_in_radians(tmp_path):
    m = _read(tmp_path, csv_text(FREQ, H, phase="rad").encode())
    np.testing.assert_allclose(m.H, H, rtol=1e-12)


def test_uff_in_its_stated_units(tmp_path):
    """UFF type 58 labelled in / mA is read in m/A (6 significant digits in the ASCII format)."""
    p = tmp_path / "m.unv"
    M.write_uff(p, M.Measured(FREQ, H), unit=("in", "mA"), factor=25.4)
    m = M.read_measured(p)
    np.testing.assert_allclose(np.abs(m.H / H - 1), 0, atol=2e-5)
    q = tmp_path / "nolabel.txt"                         # found by its first line, not its name
    q.write_bytes(p.read_bytes())
    assert M.read_measured(q).form == "uff"
