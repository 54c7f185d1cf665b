"""The sweep on a Dask LocalCluster: the same seed gives the same table with 1 and 2 workers, a
sweep over parameters reproduces `masv margins` sample by sample, and a worker killed mid-sweep
loses nothing (Dask reschedules its tasks).  One cluster for the module (starting worker
processes is the slow part): 1 worker, then scaled to 2."""
import json
import math
import os
import signal
import threading

import numpy as np
import pytest

from verification.cases import load_case
from verification.cli import main
from verification.sweep.engine import batch_bounds, run_dask, run_serial
from verification.sweep.sampling import sample_table
from verification.sweep.spec import spec_from_dict
from verification.sweep.variant import structural_variant

distributed = pytest.importorskip("distributed")

SPEC = {"sweep": {"samples": 12, "seed": 11, "method": "lhs"},
        "parameter": [{"name": "load_stiffness_scale", "distribution": "uniform", "low": 0.3, "high": 2.5},
                      {"name": "actuator.K_ac", "distribution": "uniform", "low": 0.8e8, "high": 1.6e8}]}


@pytest.fixture(scope="module")
def cluster():
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=True, dashboard_address=None) as cl, \
            distributed.Client(cl) as client:
        yield cl, client


@pytest.fixture(scope="module")
def sweep_inputs():
    case = load_case("rs25-simplex")
    params, values = sample_table(spec_from_dict(SPEC))
    return case, structural_variant(case, case.settings(False)), params, values


def _same(a, b):
    assert len(a.rows) == len(b.rows)
    for ra, rb in zip(a.rows, b.rows):
        assert ra.keys() == rb.keys()
        for k in ra:
            x, y = ra[k], rb[k]
            assert x == y or (isinstance(x, float) and math.isnan(x) and math.isnan(y)), (k, x, y)


@pytest.fixture(scope="module")
def runs(cluster, sweep_inputs):
    cl, client = cluster
    _, variant, params, values = sweep_inputs
    one = run_dask(variant, params, values, client=client)
    cl.scale(2)
    client.wait_for_workers(2, timeout=120)
    two = run_dask(variant, params, values, client=client)
    return one, two


@pytest.mark.slow
def test_same_seed_same_table_with_1_and_2_workers(runs):
    one, two = runs
    assert (one.n_workers, two.n_workers) == (1, 2)
    assert [r["sample"] for r in two.rows] == list(range(12))
    assert not any(r["error"] for r in two.rows)
    _same(one, two)


def test_rows_do_not_depend_on_the_batching_nor_on_dask(runs, cluster, sweep_inputs):
    """Chunks of 1, 5 (a ragged last one) and 12 samples, and a plain loop in this process: the
    same table to the last bit (each sample depends only on its values)."""
    _, client = cluster
    _, variant, params, values = sweep_inputs
    _, two = runs
    for size in (1, 5, 12):
        run = run_dask(variant, params, values, client=client, batch_size=size)
        assert run.n_tasks == math.ceil(12 / size)
        _same(two, run)
    ser = run_serial(variant, params, values)
    _same(two, ser)
    assert ser.cpu_s > 0 and two.cpu_s > 0


@pytest.mark.parametrize("n,threads", [(1, 1), (7, 2), (12, 2), (2000, 1), (2000, 2), (2001, 2), (50, 3)])
def test_default_batches_cover_every_sample_once_in_a_few_tasks_per_thread(n, threads):
    b = batch_bounds(n, threads)
    assert b[0][0] == 0 and b[-1][1] == n and all(x[1] == y[0] for x, y in zip(b, b[1:]))
    sizes = [hi - lo for lo, hi in b]
    assert min(sizes) >= 1 and max(sizes) - min(sizes) <= 1          # balanced within one sample
    if n >= 24 * threads:
        assert len(b) % threads == 0 and len(b) >= 4 * threads     # whole rounds, a few per thread


@pytest.mark.slow
def test_each_sample_reproduces_masv_margins(runs, sweep_inputs, tmp_path, capsys):
    """Each row against `masv margins --config` on a case file with that sample's K_L and K_ac
    written into it (the command's own path: simplex case -> MASV -> loop_break_margins)."""
    _, two = runs
    case, _, _, values = sweep_inputs
    load = case.simplex[1]
    for row, (s, k_ac) in zip(two.rows[:6], values[:6]):
        p = tmp_path / "case.toml"
        p.write_text(f"name = 'x'\nkind = 'simplex'\n[simplex.actuator]\npreset = 'rs25'\nK_ac = {float(k_ac)!r}\n"
                     f"[simplex.load]\nJ_n = {load.J_n!r}\nR = {load.R!r}\nK_L = {float(load.K_L * s)!r}\n")
        assert main(["margins", "--config", str(p), "--json"]) == 0
        m = json.loads(capsys.readouterr().out)["margins"]["A1"]
        for key, c in (("gain_margin_db", "gain_margin[A1] [dB]"), ("phase_margin_deg", "phase_margin[A1] [deg]"),
                       ("gain_crossover_hz", "gain_crossover[A1] [Hz]"), ("phase_crossover_hz", "phase_crossover[A1] [Hz]")):
            assert row[c] == pytest.approx(float(m[key]), rel=1e-9, abs=1e-9), (key, row["sample"])
        # and the load resonance is the closed form of Eq. 10 with K_L -> s K_L
        f_L = math.sqrt(s * load.K_L * load.R**2 / load.J_n) / (2 * math.pi)
        assert row["load_resonance_1 [Hz]"] == pytest.approx(f_L, rel=1e-9)


@pytest.mark.slow
def test_killing_a_worker_mid_sweep_loses_nothing(cluster, runs, sweep_inputs):
    cl, client = cluster
    _, variant, params, values = sweep_inputs
    _, two = runs
    client.wait_for_workers(2, timeout=120)
    pids = client.run(os.getpid)
    victim = min(pids)
    killed = threading.Event()

    def kill_after_first(done, total):
        if not killed.is_set():
            killed.set()
            os.kill(pids[victim], signal.SIGKILL)

    run = run_dask(variant, params, values, client=client, batch_size=1, progress=kill_after_first)
    assert killed.is_set()
    assert victim not in client.run(os.getpid) or client.run(os.getpid)[victim] != pids[victim]
    _same(two, run)


@pytest.mark.slow
def test_cli_sweep_on_a_running_scheduler_writes_table_and_report(cluster, tmp_path, capsys):
    """`masv sweep --scheduler ADDRESS` end to end on the module's cluster: Parquet and CSV with the
    same rows and the units, the HTML section with its figures embedded, the worst samples rebuilt."""
    import pandas as pd
    import pyarrow.parquet as pq

    cl, client = cluster
    spec = tmp_path / "s.toml"
    spec.write_text("[sweep]\nsamples = 6\nseed = 2\nverify_worst = 2\n[[parameter]]\nname = 'load_stiffness_scale'\n"
                    "distribution = 'grid'\nvalues = [0.3, 1.0, 2.0]\n[[parameter]]\nname = 'actuator.k_d'\n"
                    "distribution = 'uniform'\nlow = 0.8\nhigh = 1.2\nrelative = true\n")
    out = tmp_path / "out"
    rc = main(["sweep", "--case", "rs25-simplex", "--spec", str(spec), "--scheduler", cl.scheduler_address,
               "--out", str(out)])
    text = capsys.readouterr()
    assert rc == 0, text.err
    assert "samples" in text.err and "Verdict" in text.out
    t = pq.read_table(out / "sweep.parquet")
    meta = json.loads(t.schema.metadata[b"masv_sweep"])
    assert meta["units"]["phase_margin[A1] [deg]"] == "deg" and meta["units"]["load_stiffness_scale [1]"] == "1"
    df, csv = t.to_pandas(), pd.read_csv(out / "sweep.csv")
    assert len(df) == len(csv) == 18                       # 3 grid points x 6 continuous samples
    assert list(df.columns) == list(csv.columns)
    np.testing.assert_allclose(df["least_phase_margin [deg]"], csv["least_phase_margin [deg]"], rtol=1e-12)
    # K_L -> s K_L: f_L = 9.5 sqrt(s) Hz (Eq. 10), whatever the DPF gain
    np.testing.assert_allclose(df["load_resonance_1 [Hz]"], 9.4994 * np.sqrt(df["load_stiffness_scale [1]"]), rtol=1e-4)
    summary = json.loads((out / "sweep.json").read_text())
    worst = [w["sample"] for w in summary["worst"]]
    assert len(worst) == 2 and df["least_phase_margin [deg]"][worst[0]] == df["least_phase_margin [deg]"].min()
    assert all(v["passed"] and v["checks"] for v in summary["verification"].values())
    html = (out / "sweep.html").read_text()
    assert html.count("data:image/png;base64,") >= 2 and "Verdict" in html and "src='http" not in html
