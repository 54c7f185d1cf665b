"""An interrupted Green Run resumes from its completed simulations: the store of kept rows, its key
(any changed input is another key), and `masv greenrun` killed (SIGKILL, no clean-up) after its
first simulations and run again gives the results of an uninterrupted run, number for number."""
from __future__ import annotations

import json
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from fem_models.hardware.nonlinear import GimbalFriction, Nonlinear
from verification.cases import load_case
from verification.checkpoint import kept_on_interrupt, source_sha256
from verification.greenrun_store import GreenRunStore, greenrun_key

ROOT = Path(__file__).resolve().parents[1]
FRICTION = "[nonlinear.friction]\ncoulomb_torque = {t}\nvelocity_scale = 4.0e-3\nviscous = 0.0\n"


def test_a_kept_row_reads_back_bit_for_bit_and_only_for_its_own_simulation(tmp_path):
    s = GreenRunStore("cd" * 32, root=tmp_path)
    third = 1.0 / 3.0
    row = {"amplitude_A": 2e-4, "exudyn_notch_hz": np.float64(9.0 + third), "masv_df_zeta": math.nan,
           "outside": ["no notch inside the dwell band"], "exudyn_structure_body": None,
           "dwells": {"freq_hz": [7.1 + third, 1e-300, -0.0], "theta_rad": np.array([5e-4, 5e-324])}}
    s.put("single-engine", "friction", 2e-4, row)
    back = s.get("single-engine", "friction", 2e-4)
    assert back["exudyn_notch_hz"] == 9.0 + third and math.isnan(back["masv_df_zeta"])
    assert back["dwells"]["freq_hz"] == [7.1 + third, 1e-300, 0.0] and math.copysign(1, back["dwells"]["freq_hz"][2]) < 0
    assert back["dwells"]["theta_rad"] == [5e-4, 5e-324] and back["outside"] == row["outside"]
    assert back["exudyn_structure_body"] is None and list(back) == list(row)
    assert s.get("single-engine", "friction", 1e-4) is None          # another amplitude
    assert s.get("single-engine", "deadband", 2e-4) is None          # another term
    assert s.get("other-case", "friction", 2e-4) is None
    assert s.missing([("single-engine", "friction", 2e-4), ("single-engine", "linear", 2e-4)]) == \
        [("single-engine", "linear", 2e-4)]
    part = next(s.dir.glob("sim-*.json"))
    part.write_text(part.read_text()[:40])                           # a truncated part: not taken
    assert s.get("single-engine", "friction", 2e-4) is None
    s.remove()
    assert not s.dir.exists()


def test_a_store_that_cannot_be_written_warns_once_and_the_run_goes_on(tmp_path):
    said = []
    blocked = tmp_path / "a-file"
    blocked.write_text("")
    s = GreenRunStore("ef" * 32, root=blocked, progress=said.append)
    s.put("single-engine", "linear", 2e-4, {"amplitude_A": 2e-4})
    s.put("single-engine", "friction", 2e-4, {"amplitude_A": 2e-4})
    assert len(said) == 1 and said[0].startswith("warning: the completed simulations cannot be kept")
    assert s.get("single-engine", "linear", 2e-4) is None and blocked.read_text() == ""


def test_an_interrupted_run_says_where_its_simulations_are_kept(tmp_path):
    said = []
    s = GreenRunStore("ab" * 32, root=tmp_path)
    with pytest.raises(KeyboardInterrupt), kept_on_interrupt(s, said.append, "simulations", "the Green Run"):
        s.put("single-engine", "linear", 2e-4, {"amplitude_A": 2e-4})
        raise KeyboardInterrupt                                       # Ctrl-C
    assert said == [f"\nthe completed simulations are kept in {s.dir}: the same command resumes the Green Run "
                    "(KeyboardInterrupt)"]
    assert s.get("single-engine", "linear", 2e-4) == {"amplitude_A": 2e-4}


def _key(case, **change):
    nl = Nonlinear(friction=GimbalFriction(1e3, 4e-3))
    kw = dict(cases=[case], quick=True, nonlinear=nl, nonlinear_file=None, actuator="E1-pitch",
              amplitudes=(1e-4, 2e-4), dwell={"points": 5, "span": 0.2, "settle_cycles": 1, "measure_cycles": 2,
                                             "first_settle_cycles": 1, "steps_per_period": 20})
    kw.update(change)
    return greenrun_key(**kw)


def test_every_input_of_the_simulations_is_in_the_key(tmp_path):
    case = load_case("single-engine")
    base = _key(case)
    assert _key(case) == base
    nl_file = tmp_path / "nl.toml"
    nl_file.write_text(FRICTION.format(t="1.0e3"))
    with_file = _key(case, nonlinear_file=nl_file)
    nl_file.write_text("# the same elements, the file edited\n" + FRICTION.format(t="1.0e3"))
    changed = {"amplitude": _key(case, amplitudes=(1e-4, 2.0000000000000004e-4)),
               "friction": _key(case, nonlinear=Nonlinear(friction=GimbalFriction(1.001e3, 4e-3))),
               "dwell": _key(case, dwell={**{"points": 5, "span": 0.2, "settle_cycles": 1, "measure_cycles": 2,
                                             "first_settle_cycles": 1}, "steps_per_period": 21}),
               "actuator": _key(case, actuator="E1-yaw"), "quick": _key(case, quick=False),
               "case": _key(load_case("core-stage-ambient")), "file": with_file,
               "file edited": _key(case, nonlinear_file=nl_file)}
    assert len({base, *changed.values()}) == len(changed) + 1, changed


def test_the_code_version_follows_every_source_and_preset_file(tmp_path):
    for pkg in ("masv", "fem_models", "multibody", "verification"):
        (tmp_path / pkg).mkdir()
        (tmp_path / pkg / "__init__.py").write_text("")
    preset = tmp_path / "fem_models" / "rs25.toml"
    preset.write_text("K_ac = 1.2e8\n")
    first = source_sha256(tmp_path)
    (tmp_path / "README.md").write_text("not code")                  # outside the packages: no change
    assert source_sha256(tmp_path) == first
    preset.write_text("K_ac = 0.96e8\n")
    assert source_sha256(tmp_path) != first


def _greenrun(tmp_path: Path, out: str, cache: str = "cache", amplitudes: str = "1e-4,2e-4", torque: str = "1.0e3",
              **env):
    nl = tmp_path / f"nl-{torque}.toml"
    nl.write_text(FRICTION.format(t=torque))
    e = dict(os.environ, PYTHONPATH=str(ROOT), XDG_CACHE_HOME=str(tmp_path / cache), MPLBACKEND="Agg", **env)
    return subprocess.run([sys.executable, "-m", "verification.cli", "greenrun", "--case", "single-engine", "--quick",
                           "--amplitudes", amplitudes, "--dwell", "5,0.2,1,2,1,20", "--nonlinear", str(nl),
                           "--out", str(tmp_path / out)], env=e, cwd=tmp_path, capture_output=True, text=True,
                          timeout=600)


def _numbers(path: Path) -> list:
    """Every result of a results.json: the checks' values, errors and verdicts, the findings and the
    tables (without the wall-clock column)."""
    doc = json.loads(path.read_text())
    out = [doc["summary"]]
    for c in doc["cases"]:
        out.append([(k["quantity"], k["reference"]["value"], k["compared"]["value"], k["error"], k["passed"])
                    for k in c["checks"]])
        out.append([f["text"] for f in c["findings"]])
        for t in c["tables"].values():
            keep = [i for i, col in enumerate(t["columns"]) if col != "wall s"]
            out.append([[row[i] for i in keep] for row in t["rows"]])
    return out


def _stores(tmp_path: Path, cache: str = "cache") -> list:
    return sorted(p for p in (tmp_path / cache / "masv" / "greenruns").glob("*") if p.is_dir())


@pytest.mark.slow
def test_a_killed_green_run_resumes_with_the_same_results(tmp_path):
    killed = _greenrun(tmp_path, "resumed", MASV_TEST_GREENRUN_STOP_AFTER="2")
    assert killed.returncode == -9, killed.stderr[-2000:]
    assert not (tmp_path / "resumed").exists()
    (kept,) = _stores(tmp_path)
    assert len(list(kept.glob("sim-*.json"))) == 2                  # linear at 2e-4 A, friction at 1e-4 A

    # a changed amplitude or friction torque: nothing reused, the first simulation computed afresh
    for change in ({"amplitudes": "5e-5,2e-4"}, {"torque": "1.1e3"}):
        other = _greenrun(tmp_path, "other", MASV_TEST_GREENRUN_STOP_AFTER="1", **change)
        assert other.returncode == -9, other.stderr[-2000:]
        assert "resuming" not in other.stderr and "kept from" not in other.stderr, change
        assert "single-engine: linear at 0.0002 A\n" in other.stderr and "stepped sine at 0.0002 A" in other.stderr
    assert len(_stores(tmp_path)) == 3 and len(list(kept.glob("sim-*.json"))) == 2

    again = _greenrun(tmp_path, "resumed")
    assert again.returncode in (0, 1), again.stderr[-2000:]
    assert "resuming: 2 of 3 simulations were completed by an interrupted run" in again.stderr
    assert "single-engine: linear at 0.0002 A: kept" in again.stderr
    assert "single-engine: friction at 0.0001 A: kept" in again.stderr
    assert again.stderr.count("V12 single-engine: stepped sine at") == 1          # friction at 2e-4 A only
    assert "stepped sine at 0.0002 A" in again.stderr and not kept.exists()       # removed once written

    whole = _greenrun(tmp_path, "whole", cache="cache-whole")
    assert whole.returncode == again.returncode and "resuming" not in whole.stderr
    assert whole.stderr.count("V12 single-engine: stepped sine at") == 3
    a, b = _numbers(tmp_path / "resumed" / "results.json"), _numbers(tmp_path / "whole" / "results.json")
    assert a == b

    # killed once every simulation is kept, before the report: the rerun simulates nothing, builds no model
    late = _greenrun(tmp_path, "late", cache="cache-late", MASV_TEST_GREENRUN_STOP_AFTER="3")
    assert late.returncode == -9 and not (tmp_path / "late").exists(), late.stderr[-2000:]
    late = _greenrun(tmp_path, "late", cache="cache-late")
    assert late.returncode == whole.returncode, late.stderr[-2000:]
    assert "resuming: 3 of 3 simulations" in late.stderr and "simulating the other 0" in late.stderr
    assert "stepped sine at" not in late.stderr and "netgen: meshing" not in late.stderr
    assert _numbers(tmp_path / "late" / "results.json") == b
    checks = a[1]
    assert len(checks) == 3 and all(math.isfinite(v) for c in checks for v in c[1:3])
