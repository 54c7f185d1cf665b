"""masv sweep: bad input exits 2 naming the field, before any FEM or cluster; the sampling is
what the spec says (Latin hypercube strata, truncated-normal bounds, grids crossed)."""
import numpy as np
import pytest

from verification.cli import main
from verification.sweep.sampling import sample_table
from verification.sweep.spec import spec_from_dict

GOOD = """[sweep]
samples = 8
seed = 2
[[parameter]]
name = "load_stiffness_scale"
distribution = "uniform"
low = 0.5
high = 2.0
"""


def _run(tmp_path, text, *extra, case="rs25-simplex"):
    p = tmp_path / "s.toml"
    p.write_text(text)
    return main(["sweep", "--case", case, "--spec", str(p), "--out", str(tmp_path / "out"), *extra])


@pytest.mark.parametrize("text, field", [
    (GOOD.replace("load_stiffness_scale", "stiffness"), "parameter[0].name"),
    (GOOD.replace('"uniform"', '"lognormal"'), "parameter[0].distribution"),
    (GOOD.replace("low = 0.5\n", ""), "parameter[0].low"),
    (GOOD.replace("high = 2.0", "high = 0.1"), "parameter[0].high"),
    (GOOD.replace("low = 0.5", "low = -0.5"), "parameter[0].low"),
    (GOOD.replace("samples = 8", "samples = 0"), "sweep.samples"),
    (GOOD.replace("seed = 2", "method = 'halton'"), "sweep.method"),
    (GOOD.replace("seed = 2", "metric = 'beauty'"), "sweep.metric"),
    (GOOD.replace("seed = 2", "colour = 1"), "sweep"),
    (GOOD.replace('"load_stiffness_scale"', '"actuator.K_oil"'), "parameter[0].name"),
    (GOOD.replace('"load_stiffness_scale"', '"actuator[B7].K_ac"'), "parameter[0].name"),
    (GOOD.replace('"load_stiffness_scale"', '"thrust"'), "parameter[0].name"),       # simplex: no thrust
    (GOOD.replace('"load_stiffness_scale"', '"zeta"').replace("2.0", "1.5"), "parameter[0].high"),
    (GOOD + 'mean = 1.0\n', "parameter[0].mean"),                                   # not used by uniform
    (GOOD.replace('"uniform"', '"normal"'), "parameter[0].mean"),                   # normal needs mean, std
    (GOOD.replace('distribution = "uniform"\nlow = 0.5\nhigh = 2.0', 'distribution = "grid"\nvalues = []'),
     "parameter[0].values"),
    ("[sweep]\nsamples = 4\n", "parameter"),
    (GOOD + GOOD.split("\n", 3)[3].replace("[[parameter]]", "[[parameter]]"), "parameter[1].name"),   # twice
    ("[sweep\n", "s.toml"),
    (GOOD + "relative = true\n", "parameter[0].relative"),                       # a scale is already a factor
])
def test_bad_spec_exits_2_naming_the_field(tmp_path, capsys, text, field):
    assert _run(tmp_path, text) == 2
    err = capsys.readouterr().err
    assert field in err, err
    assert "Traceback" not in err
    assert not (tmp_path / "out").exists()         # nothing written, nothing built


@pytest.mark.parametrize("extra, field", [(["--samples", "0"], "--samples"), (["--workers", "0"], "--workers"),
                                          (["--scheduler", "localhost"], "--scheduler"),
                                          (["--metric", "x"], "--metric"), (["--verify-worst", "-1"], "--verify-worst")])
def test_bad_arguments_exit_2(tmp_path, capsys, extra, field):
    assert _run(tmp_path, GOOD, *extra) == 2
    assert field in capsys.readouterr().err


def test_unknown_case_and_missing_spec_exit_2(tmp_path, capsys):
    assert _run(tmp_path, GOOD, case="no-such-case") == 2
    assert "case" in capsys.readouterr().err
    assert main(["sweep", "--case", "rs25-simplex", "--spec", str(tmp_path / "absent.toml")]) == 2


def _spec(params, **sw):
    return spec_from_dict({"sweep": sw, "parameter": params})


def test_latin_hypercube_has_one_sample_per_stratum_and_is_seeded():
    spec = _spec([{"name": "actuator.K_ac", "distribution": "uniform", "low": 1e8, "high": 2e8},
                  {"name": "actuator.tau_d", "distribution": "uniform", "low": 0.1, "high": 0.5}], samples=16, seed=4)
    _, v = sample_table(spec)
    assert v.shape == (16, 2)
    for k, (lo, hi) in enumerate(((1e8, 2e8), (0.1, 0.5))):
        strata = np.floor((v[:, k] - lo) / (hi - lo) * 16).astype(int)
        assert sorted(strata) == list(range(16))
    assert np.array_equal(sample_table(spec)[1], v)
    assert not np.array_equal(sample_table(_spec(spec_to_params(spec), samples=16, seed=5))[1], v)


def spec_to_params(spec):
    return [{"name": p.name, "distribution": p.distribution, "low": p.low, "high": p.high} for p in spec.parameters]


def test_truncated_normal_stays_in_bounds_and_grid_is_crossed():
    spec = _spec([{"name": "thrust", "distribution": "normal", "mean": 1.86e6, "std": 1e5, "low": 1.82e6, "high": 1.9e6},
                  {"name": "load_stiffness_scale", "distribution": "grid", "values": [0.5, 1.0, 2.0]}],
                 samples=32, method="sobol", seed=1)
    params, v = sample_table(spec)
    assert [p.name for p in params] == ["load_stiffness_scale", "thrust"]
    assert v.shape == (96, 2)
    assert np.all((v[:, 1] >= 1.82e6) & (v[:, 1] <= 1.9e6))
    # the same continuous samples at every grid point (common random numbers)
    assert np.array_equal(v[:32, 1], v[32:64, 1]) and np.array_equal(v[:32, 1], v[64:, 1])
    assert np.array_equal(np.unique(v[:, 0]), [0.5, 1.0, 2.0])
    # a symmetric truncation about the mean: the sample mean is near the mean
    assert abs(v[:32, 1].mean() - 1.86e6) < 0.01e6


def test_relative_thrust_on_an_unloaded_case_is_refused(tmp_path, capsys):
    """Ambient test stand: no nominal thrust, so a relative thrust would silently stay 0."""
    text = GOOD.replace('"load_stiffness_scale"', '"thrust"') + "relative = true\n"
    assert _run(tmp_path, text, case="single-engine") == 2
    assert "parameter[0].relative" in capsys.readouterr().err
