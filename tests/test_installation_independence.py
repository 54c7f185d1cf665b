"""Deterministic results that do not depend on the installation.

Two runs of the same case give the same results.json, byte for byte apart from the creation time,
the timings and the installation record, one with slycot installed and one without it
(python-control switches several algorithms to slycot when it finds it).  The same comparison
therefore shows both that a run is reproducible (seeded ARPACK starts, stable ordering) and that
it does not depend on the optional package.

Each run is a subprocess; the "without" run blocks ``import slycot`` before anything is imported,
which is what python-control sees on an installation without it."""
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
BLOCK = "import sys; sys.modules['slycot'] = None; "


def _run(tmp: Path, case: str, block: bool, quick: bool = False) -> dict:
    out = tmp / ("without" if block else "with")
    code = (BLOCK if block else "") + "import sys; from verification.cli import main; sys.exit(main(sys.argv[1:]))"
    argv = [sys.executable, "-c", code, "verify", "--case", case, "--out", str(out)] + (["--quick"] if quick else [])
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    p = subprocess.run(argv, cwd=tmp, env=env, capture_output=True, text=True, timeout=600)
    assert p.returncode in (0, 1), p.stderr[-2000:]
    return json.loads((out / "results.json").read_text())


def _strip(doc: dict) -> dict:
    """Everything but what may differ between two identical runs: creation time, timings and
    the installation record itself."""
    doc = json.loads(json.dumps(doc))
    for k in ("created", "provenance", "command"):
        doc.pop(k, None)
    for c in doc["cases"]:
        c.pop("timings", None)
        c.get("settings", {}).pop("exudyn_realtime_factor", None)
    return doc


def test_slycot_is_installed_for_this_test():
    import control

    if not control.slycot_check():
        if os.environ.get("CI"):
            pytest.fail("slycot is part of the test extra: install it (pip install '.[test]')")
        pytest.skip("slycot not installed (pip install '.[test]')")


@pytest.mark.slow
@pytest.mark.parametrize("case,quick", [("rs25-simplex", False), ("single-engine", True)])
def test_two_runs_are_byte_identical_with_and_without_slycot(tmp_path, case, quick):
    import control

    if not control.slycot_check():
        pytest.skip("slycot not installed")
    with_ = _run(tmp_path, case, block=False, quick=quick)
    without = _run(tmp_path, case, block=True, quick=quick)
    assert with_["provenance"]["packages"].get("slycot")       # installed (blocked in the other run)
    a, b = _strip(with_), _strip(without)
    assert json.dumps(a, sort_keys=True) == json.dumps(b, sort_keys=True)
