"""`masv sweep` end to end on the core stage (quick settings): a small dispersion of every
actuator's stiffness and the structure's stiffness, run on a one-worker LocalCluster, its worst
sample (least phase margin) rebuilt from the hardware with E -> s E and cross-checked in Exudyn
(V6-V9) and against the sweep's own row (SW).  Slow: a FEM, Exudyn and a verification (~2 min)."""
import json

import numpy as np
import pytest

from verification.cli import main

pytest.importorskip("distributed")
pytest.importorskip("exudyn")


@pytest.mark.slow
def test_core_stage_sweep_with_its_worst_sample_verified_in_exudyn(tmp_path, capsys):
    spec = tmp_path / "s.toml"
    spec.write_text("[sweep]\nsamples = 4\nmethod = 'lhs'\nseed = 3\nverify_worst = 1\n"
                    "[[parameter]]\nname = 'load_stiffness_scale'\ndistribution = 'uniform'\nlow = 0.6\nhigh = 1.6\n"
                    "[[parameter]]\nname = 'actuator.K_ac'\ndistribution = 'uniform'\nlow = 0.9\nhigh = 1.1\n"
                    "relative = true\n")
    out = tmp_path / "out"
    rc = main(["sweep", "--case", "core-stage-ambient", "--quick", "--spec", str(spec), "--workers", "1",
               "--out", str(out)])
    text = capsys.readouterr()
    assert rc == 0, text.out + text.err
    summary = json.loads((out / "sweep.json").read_text())
    assert summary["samples"] == 4 and len(summary["worst"]) == 1
    import pandas as pd

    df = pd.read_csv(out / "sweep.csv")
    pm = df["least_phase_margin [deg]"].to_numpy()
    worst = summary["worst"][0]["sample"]
    assert pm[worst] == pm.min()
    # E -> s E: f_L rises with s, nearly as sqrt(s) (the gimbal springs K_n and the loads, which are
    # not scaled, keep it from being exact)
    f_l, s = df["lowest_load_resonance [Hz]"].to_numpy(), df["load_stiffness_scale [1]"].to_numpy()
    order = np.argsort(s)
    assert np.all(np.diff(f_l[order]) > 0)
    np.testing.assert_allclose(f_l / np.sqrt(s), (f_l / np.sqrt(s))[0], rtol=1e-2)
    (v,) = summary["verification"].values()
    assert v["passed"] and not v["error"]
    assert {"V6", "V7", "V8", "V9", "SW"} <= {c["id"] for c in v["checks"]}
    assert all(c["passed"] for c in v["checks"])
    # the rebuilt model's least phase margin is the sweep row's (SW check)
    sw_pm = [c for c in v["checks"] if c["id"].startswith("SW") and "phase margin" in c["quantity"]]
    assert sw_pm and sw_pm[0]["compared"]["value"] == pytest.approx(pm[worst], rel=1e-12)
    assert abs(sw_pm[0]["reference"]["value"] - pm[worst]) < 0.01
