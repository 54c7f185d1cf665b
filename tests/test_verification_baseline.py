"""V11 baselines: the stored files, the check that compares with them, and their update."""
import json
import math

import pytest

from masv.params import rs25_reference, total_stiffness
from masv.validation import ValidationError
from verification import tolerances as tol
from verification.baseline import (baseline_checks, has_baseline, load_baseline, update_baseline)
from verification.cases import case_names


def test_every_embedded_case_has_default_and_quick_baselines():
    for name in case_names():
        assert has_baseline(name, False) and has_baseline(name, True), name


def test_stored_simplex_baseline_is_the_closed_form():
    """Eqs. 9-10 by hand: omega_L^2 = K_L R^2 / J_n, omega_p^2 = K_T R^2 / J_n with K_T the series
    spring of the oil column K_ac and the load K_L (plus K_n = 0)."""
    act, load = rs25_reference()
    K_T = 1.0 / (1.0 / act.K_ac + 1.0 / load.K_L)
    assert total_stiffness(load.K_L, act.K_ac) == pytest.approx(K_T, rel=1e-12)
    f_L = math.sqrt(load.K_L * load.R**2 / load.J_n) / (2 * math.pi)
    f_p = math.sqrt(K_T * load.R**2 / load.J_n) / (2 * math.pi)
    entry = load_baseline("rs25-simplex")["entries"]["default"]
    assert entry["load_resonance_hz"][0] == pytest.approx(f_L, rel=1e-12)
    assert entry["pendulum_hz"][0] == pytest.approx(f_p, rel=1e-12)
    assert 6.0 < f_p < f_L < 12.0


def test_check_passes_inside_and_fails_outside_the_tolerance(tmp_path):
    vals = {"pendulum_hz": [7.8, 7.9], "load_resonance_hz": [9.5, 9.6], "antiresonance_hz": [9.5, 9.5],
            "actuators": ["A", "B"]}
    update_baseline("x", False, vals, tmp_path)
    assert not has_baseline("x", True, tmp_path)            # the quick entry is separate
    inside = dict(vals, pendulum_hz=[7.8 * (1 + 0.5 * tol.V11_REL), 7.9])
    outside = dict(vals, load_resonance_hz=[9.5, 9.6 * (1 + 2 * tol.V11_REL)])
    assert all(c.passed for c in baseline_checks("x", False, inside, tmp_path))
    bad = [c for c in baseline_checks("x", False, outside, tmp_path) if not c.passed]
    assert [c.quantity for c in bad] == ["load-resonance mode 2 frequency"]
    fewer = dict(vals, pendulum_hz=[7.8])
    assert not all(c.passed for c in baseline_checks("x", False, fewer, tmp_path))


def test_update_keeps_the_other_entry_and_bad_files_are_named(tmp_path):
    update_baseline("x", False, {"pendulum_hz": [1.0]}, tmp_path)
    update_baseline("x", True, {"pendulum_hz": [2.0]}, tmp_path)
    data = json.loads((tmp_path / "x.json").read_text())
    assert data["entries"]["default"]["pendulum_hz"] == [1.0]
    assert data["entries"]["quick"]["pendulum_hz"] == [2.0]
    (tmp_path / "y.json").write_text("{not json")
    with pytest.raises(ValidationError, match="y.json"):
        load_baseline("y", tmp_path)
    (tmp_path / "z.json").write_text(json.dumps({"format": "other", "version": 1}))
    with pytest.raises(ValidationError, match="format"):
        load_baseline("z", tmp_path)
