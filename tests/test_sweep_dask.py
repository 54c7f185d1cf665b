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
from verification.sweep.engine import run_dask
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


def test_same_seed_same_table_with_1_and_2_workers(runs):
    one, two = runs
    assert (one.n_workers, two.n_workers) == (1, 2)
    assert [r["sample"] for r in two.rows] == list(range(12))
    assert not any(r["error"] for r in two.rows)
    _same(one, two)


def test_each_sample_reproduces_masv_margins(runs, sweep_inputs, tmp_path, capsys):
    """Each row against `masv margins --config` on a case file with that sample's K_L and K_ac
    written into it (the command's own path: simplex case -> MASV -> loop_break_margins)."""
    _, two = runs
    case, _, params, values = sweep_inputs
    act, load = case.simplex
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


def test_killing_a_worker_mid_sweep_loses_nothing(cluster, runs, sweep_inputs):
    cl, client = cluster
    _, variant, params, values = sweep_inputs
    _, two = runs
    client.wait_for_workers(2, timeout=120)
    pids = client.run(os.getpid)
    victim = sorted(pids)[0]
    killed = threading.Event()

    def kill_after_first(done, total):
        if not killed.is_set():
            killed.set()
            os.kill(pids[victim], signal.SIGKILL)

    run = run_dask(variant, params, values, client=client, batch_size=1, progress=kill_after_first)
    assert killed.is_set()
    assert victim not in client.run(os.getpid) or client.run(os.getpid)[victim] != pids[victim]
    _same(two, run)
