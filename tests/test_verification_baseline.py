"""V11 baselines: the stored files, the check that compares with them, and their update."""
import json
import math

import pytest

from masv.params import rs25_reference, total_stiffness
from masv.validation import ValidationError
from verification import tolerances as tol
from verification.baseline import (BASELINE_DIR, baseline_checks, find_baseline, load_baseline_file,
                                   store_baseline)
from verification.cases import case_names, load_case


@pytest.mark.slow
def test_every_embedded_case_has_default_and_quick_baselines():
    for name in case_names():
        case = load_case(name)
        for quick in (False, True):
            found = find_baseline(case, quick)
            assert found is not None, (name, quick)
            assert found[1].parent == BASELINE_DIR and found[0]["case"] == name


def test_stored_simplex_baseline_is_the_closed_form():
    """Eqs. 9-10 by hand: omega_L^2 = K_L R^2 / J_n, omega_p^2 = K_T R^2 / J_n with K_T the series
    spring of the oil column K_ac and the load K_L (plus K_n = 0)."""
    act, load = rs25_reference()
    K_T = 1.0 / (1.0 / act.K_ac + 1.0 / load.K_L)
    assert total_stiffness(load.K_L, act.K_ac) == pytest.approx(K_T, rel=1e-12)
    f_L = math.sqrt(load.K_L * load.R**2 / load.J_n) / (2 * math.pi)
    f_p = math.sqrt(K_T * load.R**2 / load.J_n) / (2 * math.pi)
    entry = find_baseline(load_case("rs25-simplex"), False)[0]["values"]
    assert entry["load_resonance_hz"][0] == pytest.approx(f_L, rel=1e-12)
    assert entry["pendulum_hz"][0] == pytest.approx(f_p, rel=1e-12)
    assert 6.0 < f_p < f_L < 12.0


def test_check_passes_inside_and_fails_outside_the_tolerance(tmp_path):
    vals = {"pendulum_hz": [7.8, 7.9], "load_resonance_hz": [9.5, 9.6], "antiresonance_hz": [9.5, 9.5],
            "actuators": ["A", "B"]}
    case = load_case("single-engine")
    store_baseline(case, False, vals, tmp_path)
    assert find_baseline(case, True, [tmp_path])[1].parent == BASELINE_DIR   # the quick entry is separate
    entry = find_baseline(case, False, [tmp_path])[0]["values"]
    inside = dict(vals, pendulum_hz=[7.8 * (1 + 0.5 * tol.V11_REL), 7.9])
    outside = dict(vals, load_resonance_hz=[9.5, 9.6 * (1 + 2 * tol.V11_REL)])
    assert all(c.passed for c in baseline_checks(entry, inside))
    bad = [c for c in baseline_checks(entry, outside) if not c.passed]
    assert [c.quantity for c in bad] == ["load-resonance mode 2 frequency"]
    fewer = dict(vals, pendulum_hz=[7.8])
    assert not all(c.passed for c in baseline_checks(entry, fewer))


def test_bad_files_are_named(tmp_path):
    case = load_case("rs25-simplex")
    p = store_baseline(case, False, {"pendulum_hz": [1.0]}, tmp_path)
    assert find_baseline(case, False, [tmp_path])[0]["values"]["pendulum_hz"] == [1.0]
    data = json.loads(p.read_text())
    data["key_document"]["simplex"]["load"]["K_L"] *= 2     # edited by hand: the key no longer matches
    p.write_text(json.dumps(data))
    with pytest.raises(ValidationError, match="key"):
        load_baseline_file(p)
    p.write_text("{not json")
    with pytest.raises(ValidationError, match=p.name):
        load_baseline_file(p)
    p.write_text(json.dumps({"format": "other", "version": 2}))
    with pytest.raises(ValidationError, match="format"):
        load_baseline_file(p)
