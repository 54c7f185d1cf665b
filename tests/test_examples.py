"""Every script under examples/ runs, and its result matches a closed form computed here by hand.

The reference values use the representative RS-25 numbers of SPEC Section 5 written out again
(J_n = 9.0e3 kg m^2, R = 0.75 m, K_L = 5.70e7 N/m, K_ac = 1.2e8 N/m, DC gain k_tm / k_fb = 10 m/A),
not the package's constants, so a change of either side shows.
"""
from __future__ import annotations

import importlib.util
import math
import os
import subprocess
import sys
from pathlib import Path

import pytest

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"

J_N, R, K_L, K_AC = 9.0e3, 0.75, 5.70e7, 1.2e8
K_T = 1.0 / (1.0 / K_L + 1.0 / K_AC)


def _run(name: str) -> dict:
    spec = importlib.util.spec_from_file_location(f"example_{name}", EXAMPLES / f"{name}.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod.main()


def test_every_example_is_tested_here():
    tested = {"simplex_resonances", "masv_margins"}
    assert {p.stem for p in EXAMPLES.glob("*.py")} == tested


def test_simplex_notch_is_the_load_resonance_of_eq_10():
    r = _run("simplex_resonances")
    f_L = math.sqrt(K_L * R**2 / J_N) / (2 * math.pi)          # 9.49943 Hz
    f_p = math.sqrt(K_T * R**2 / J_N) / (2 * math.pi)          # 7.82171 Hz
    assert r["load_resonance_hz"] == pytest.approx(f_L, rel=1e-12)
    assert r["pendulum_hz"] == pytest.approx(f_p, rel=1e-12)
    assert r["notch_zero_hz"] == pytest.approx(f_L, rel=1e-9)   # an exact zero of x_a/i_c
    assert abs(r["notch_response_hz"] - f_L) <= 28.0 / 20000    # one step of the example's grid


def test_masv_from_modal_data_has_eq_9_and_the_servo_dc_gain():
    r = _run("masv_margins")
    K_n = 1.0e6
    assert r["pendulum_hz"] == pytest.approx(math.sqrt((K_T * R**2 + K_n) / J_N) / (2 * math.pi), rel=1e-9)
    assert r["load_resonance_hz"] == pytest.approx(math.sqrt((K_L * R**2 + K_n) / J_N) / (2 * math.pi), rel=1e-9)
    assert r["dc_gain_m_per_A"] == pytest.approx(10.0, rel=1e-6)
    assert r["gain_margin_db"] > 6.0 and r["phase_margin_deg"] > 30.0    # the stated requirement


def test_an_example_runs_as_the_script_its_docstring_says(tmp_path):
    p = subprocess.run([sys.executable, str(EXAMPLES / "simplex_resonances.py")], capture_output=True, text=True,
                       cwd=tmp_path, timeout=120, env={**os.environ, "PYTHONPATH": str(EXAMPLES.parent)})
    assert p.returncode == 0, p.stderr
    assert "load resonance, Eq. 10:" in p.stdout and "Traceback" not in p.stderr
    assert not list(tmp_path.iterdir())                        # it writes nothing
