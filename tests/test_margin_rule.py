"""The margin rule of ``masv.margins`` (module docstring): a margin is the distance of the loop's
crossings from -1, the minimum over crossings; signs and ties on a closed-form loop with two gain
crossovers, and the RS-25 loop below 6.6 Hz (three crossovers, one of them past -180 deg) through
`masv margins` and the sweep's row.

The closed-form loop: ``L(f) = exp((f - f1)(f2 - f) / k) exp(j phi(f))`` with ``phi`` linear
in ``f``: ``|L| = 1`` exactly at ``f1`` and ``f2`` (above 1 between them), the signed phase
margins there are ``phi(f1) + 180`` and ``phi(f2) + 180`` wrapped, and the one phase crossover
(``phi = -180 deg``) is at a frequency and gain given in closed form.
"""
import json
import math

import numpy as np
import pytest

from masv.margins import loop_margins
from verification.cases import load_case
from verification.cli import main
from verification.sweep.engine import evaluate_sample
from verification.sweep.sampling import sample_table
from verification.sweep.spec import spec_from_dict
from verification.sweep.variant import structural_variant

F1, F2, K = 1.0, 4.0, 1.0
GRID = np.geomspace(0.1, 10.0, 2000)


def two_crossover_loop(p1_deg, p2_deg):
    """A loop with gain crossovers at F1, F2 whose signed phase margins are p1, p2 (deg): the phase
    falls linearly from -180 + p1 at F1 to -180 + p2 - 360 at F2 when p2 < 0 (past -180: the second
    crossing lies in the upper half plane, |p2| of phase lead from -1)."""
    phi1 = math.radians(-180.0 + p1_deg)
    phi2 = math.radians(-180.0 + p2_deg)
    slope = (phi2 - phi1) / (F2 - F1)

    def L(f):
        f = np.asarray(f, float)
        return np.exp((f - F1) * (F2 - f) / K) * np.exp(1j * (phi1 + slope * (f - F1)))
    return L, phi1, slope


def _phase_crossover(phi1, slope):
    f = F1 + (math.radians(-180.0) - phi1) / slope
    return f, -20.0 * math.log10(math.exp((f - F1) * (F2 - f) / K))


@pytest.mark.parametrize("delta", [-0.3, -1e-6, 1e-6, 0.3])
def test_near_tie_of_opposite_signs_gives_the_distance_not_a_sign(delta):
    """p1 = +40, p2 = -(40 + delta): the old rule (signed value of the nearest) flipped from +40 to
    -39.7 as delta crossed 0; the distance rule gives min(40, 40 + delta) >= 0 on both sides, at
    the crossover it comes from, and keeps the signed values."""
    L, phi1, slope = two_crossover_loop(40.0, -(40.0 + delta))
    m = loop_margins(L, GRID)
    assert m.gain_crossings_hz == pytest.approx((F1, F2), rel=1e-9)
    assert m.phase_margins_deg == pytest.approx((40.0, -(40.0 + delta)), abs=1e-7)
    assert m.phase_margin_deg == pytest.approx(min(40.0, 40.0 + delta), abs=1e-7)
    assert m.phase_margin_deg > 0
    assert m.gain_crossover_hz == pytest.approx(F2 if delta < 0 else F1, rel=1e-9)
    # the phase crossover between the two: |L| > 1 there, so a gain REDUCTION of |g| dB reaches -1
    f_pc, g = _phase_crossover(phi1, slope)
    assert g < 0
    assert m.phase_crossings_hz == pytest.approx((f_pc,), rel=1e-9)
    assert m.gain_margins_db == pytest.approx((g,), rel=1e-9)
    assert m.gain_margin_db == pytest.approx(-g, rel=1e-9)


def test_margin_is_continuous_through_the_tie():
    """The reported phase margin as p2 passes through -p1: a continuous V, no jump of 2 |p|."""
    deltas = np.linspace(-0.5, 0.5, 21)
    pm = np.array([loop_margins(two_crossover_loop(40.0, -(40.0 + d))[0], GRID).phase_margin_deg for d in deltas])
    assert pm == pytest.approx(40.0 + np.minimum(deltas, 0.0), abs=1e-7)
    assert np.max(np.abs(np.diff(pm))) <= 0.05 + 1e-7


def test_exact_tie_reports_the_lower_crossover():
    """Equal distances (p1 = +40, p2 = -40): the value is 40 either way; the frequency reported is the
    lower crossover's, whatever the crossings' order of discovery."""
    m = loop_margins(two_crossover_loop(40.0, -40.0)[0], GRID)
    assert m.phase_margin_deg == pytest.approx(40.0, abs=1e-7)
    assert m.gain_crossover_hz == pytest.approx(F1, rel=1e-9)


def test_same_sign_crossings_take_the_smaller():
    """Both crossings short of -180 deg (p1 = +50, p2 = +20): the phase falls from -130 to -160 deg;
    the margin is 20 deg at F2.  The phase reaches -180 deg beyond F2 where |L| < 1: a positive
    gain margin there, in closed form."""
    L, phi1, slope = two_crossover_loop(50.0, 20.0)
    m = loop_margins(L, GRID)
    assert m.phase_margins_deg == pytest.approx((50.0, 20.0), abs=1e-7)
    assert m.phase_margin_deg == pytest.approx(20.0, abs=1e-7)
    assert m.gain_crossover_hz == pytest.approx(F2, rel=1e-9)
    f_pc, g = _phase_crossover(phi1, slope)
    assert f_pc > F2 and g > 0
    assert m.gain_margin_db == pytest.approx(g, rel=1e-9)


def test_single_crossover_past_minus_180_keeps_its_sign_in_the_signed_values():
    """An integrator with delay, L = w_c / (j w) e^{-j w tau}: one crossover at w_c with phase
    -90 - w_c tau deg; with w_c tau = 120 deg the signed margin is -30 deg, the distance 30."""
    wc, tau = 2 * math.pi * 2.0, math.radians(120.0) / (2 * math.pi * 2.0)

    def L(f):
        w = 2 * math.pi * np.asarray(f, float)
        return wc / (1j * w) * np.exp(-1j * w * tau)
    m = loop_margins(L, GRID)
    assert m.gain_crossings_hz == pytest.approx((2.0,), rel=1e-9)
    assert m.phase_margins_deg == pytest.approx((-30.0,), abs=1e-7)
    assert m.phase_margin_deg == pytest.approx(30.0, abs=1e-7)


# -- the RS-25 loop below 6.6 Hz: `masv margins` and the sweep agree on the rule ----------------

def _rs25_case_file(tmp_path, s):
    load = load_case("rs25-simplex").simplex[1]
    p = tmp_path / "case.toml"
    p.write_text(f"name = 'x'\nkind = 'simplex'\n[simplex.actuator]\npreset = 'rs25'\n"
                 f"[simplex.load]\nJ_n = {load.J_n!r}\nR = {load.R!r}\nK_L = {float(load.K_L * s)!r}\n")
    return p


@pytest.mark.parametrize("s", [0.3, 0.45, 0.5])
def test_rs25_below_the_octave_masv_margins_and_the_sweep_row_agree(tmp_path, capsys, s):
    """f_L = 9.5 sqrt(s) Hz = 5.2, 6.4, 6.7 Hz: three gain crossovers, the middle one past -180 deg
    (signed margin about -80 deg).  `masv margins` and the sweep's row give the same positive
    margin, the least distance over the crossings, on either side of 6.6 Hz where the old rule's
    sign flipped."""
    assert main(["margins", "--config", str(_rs25_case_file(tmp_path, s)), "--json"]) == 0
    m = json.loads(capsys.readouterr().out)["margins"]["A1"]
    signed = m["phase_margins_deg"]
    assert len(signed) == 3 and signed[1] < -70 and signed[0] > 70 and signed[2] > 70
    assert m["phase_margin_deg"] == pytest.approx(min(abs(p) for p in signed), rel=1e-12)
    assert m["gain_margin_db"] == pytest.approx(min(abs(g) for g in m["gain_margins_db"]), rel=1e-12)
    case = load_case("rs25-simplex")
    params, _ = sample_table(spec_from_dict({"sweep": {"samples": 1}, "parameter": [
        {"name": "load_stiffness_scale", "distribution": "uniform", "low": 0.2, "high": 3.0}]}))
    row = evaluate_sample(structural_variant(case, case.settings(False)), params, np.array([s]))
    for key, c in (("gain_margin_db", "gain_margin[A1] [dB]"), ("phase_margin_deg", "phase_margin[A1] [deg]"),
                   ("gain_crossover_hz", "gain_crossover[A1] [Hz]"), ("phase_crossover_hz", "phase_crossover[A1] [Hz]")):
        assert row[c] == pytest.approx(float(m[key]), rel=1e-9, abs=1e-9), key
    assert row["least_phase_margin [deg]"] > 70
