"""Worker processes of a run (``verification.workers``): a step computed in a spawned
worker gives exactly what the main process computes from the same inputs, and the runner's
parallel run equals its serial one."""
from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from verification import workers
from verification.cases import case_path, load_case_file
from verification.suite import fem, time_response


def _rows(res):
    """Every check's identity and numbers, floats by ``repr`` (exact, and NaN equals NaN)."""
    return [(c.id, c.quantity, repr(c.value), repr(c.reference), repr(c.error), c.passed) for c in res.checks]


def test_serial_switch(monkeypatch):
    monkeypatch.setenv("MASV_SERIAL", "1")
    assert not workers.parallel() and workers.start(sum, [1, 2]) is None
    monkeypatch.delenv("MASV_SERIAL")
    assert workers.parallel() == ((__import__("os").cpu_count() or 1) > 1)


def test_worker_error_reaches_the_caller():
    p = workers.Pending(int, "not a number")
    with pytest.raises(ValueError):
        p.result()
    p.close()                                          # closing twice is harmless


def _fresh(fn, *args):
    """``fn(*args)`` in a fresh spawned process: what the main process of a run computes.  The
    test process itself carries the state of every earlier test (caches, loaded libraries); in a
    full ``--run-slow`` run its results differed from a fresh process's by up to 1.6e-9 relative
    (V9 histories), which says nothing about a run."""
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor

    with ProcessPoolExecutor(1, mp_context=multiprocessing.get_context("spawn")) as ex:
        return ex.submit(fn, *args).result()


def _fe_checks_fresh():
    return fem.fe_checks(load_case_file(case_path("single-engine")).hardware)


def _step_both():
    """A run's two sides, in one (fresh) main process: the worker's simulation of a fresh model and
    the main process's simulation of the model it built and linearised itself."""
    from verification.formulations import build

    case = load_case_file(case_path("single-engine"))
    st = dataclasses.replace(case.settings(True), step_duration=0.02)
    f = build(case, st)
    # (directly: on this clamped RBE2 structure the run itself simulates in the main process)
    there = workers.Pending(time_response._worker_step_simulation, f.mesh, f.hardware, f.settings, f.damping).result()
    here = time_response.step_simulation(f.exudyn, f.hardware, st)
    return here, there


@pytest.mark.slow
def test_fe_checks_in_a_worker_are_bit_identical():
    hw = load_case_file(case_path("single-engine")).hardware
    here = _fresh(_fe_checks_fresh)
    there = workers.Pending(fem.fe_checks, hw).result()
    assert _rows(there) == _rows(here) and len(here.checks) >= 4
    assert [f.text if hasattr(f, "text") else f for f in there.findings] == \
           [f.text if hasattr(f, "text") else f for f in here.findings]


@pytest.mark.slow
def test_step_simulation_in_a_worker_is_bit_identical():
    """The worker builds a fresh Exudyn model from the pickled inputs; the main process simulates
    the model it built (and linearised) itself: the same time histories, bit for bit."""
    here, there = _fresh(_step_both)
    for k in ("x_a", "f", "x_i", "beta_pitch", "beta_yaw"):
        for name, v in getattr(here, k).items():
            np.testing.assert_array_equal(getattr(there, k)[name], v)
    np.testing.assert_array_equal(there.time, here.time)


def test_out_of_order_step_is_spliced_back_where_a_serial_run_has_it():
    """``runner._Mark``: a step run late (V9, taken from the worker after the plots) ends up in the
    lists and dicts exactly where it would be had it run in place."""
    from verification.checks import CaseResult
    from verification.runner import _Mark

    def add(res, tag):
        res.checks.append(f"check {tag}")
        res.add_finding(f"finding {tag}")
        res.add_figure(f"fig {tag}", object(), tag)
        res.settings[f"setting {tag}"] = tag

    serial, late = CaseResult("x"), CaseResult("x")
    for tag in ("A", "V9", "B", "C"):
        add(serial, tag)
    add(late, "A")
    mark = _Mark(late)
    add(late, "B")
    add(late, "C")
    after = _Mark(late)
    add(late, "V9")
    mark.splice(late, after)
    assert late.checks == serial.checks
    assert [f.text for f in late.findings] == [f.text for f in serial.findings]
    assert list(late.figures) == list(serial.figures) and list(late.figure_checks) == list(serial.figure_checks)
    assert list(late.settings) == list(serial.settings)


def _run_single_engine_quick(serial: bool):
    import os

    if serial:
        os.environ["MASV_SERIAL"] = "1"
    from verification.runner import run_case

    res = run_case(load_case_file(case_path("single-engine")), quick=True)
    return (_rows(res), [f.text for f in res.findings], list(res.figures), list(res.figure_checks),
            {k: repr(v) for k, v in res.settings.items()})


@pytest.mark.slow
def test_parallel_run_equals_serial_run():
    """The runner with its worker process (V3/V4 in the worker, taken after the plots) against
    ``MASV_SERIAL=1``: the same checks with the same numbers, findings, figures and settings, in
    the same order (each run in a fresh process)."""
    par, ser = _fresh(_run_single_engine_quick, False), _fresh(_run_single_engine_quick, True)
    par_settings, ser_settings = par[-1], ser[-1]
    assert par[:-1] == ser[:-1]
    assert list(par_settings) == list(ser_settings)
    assert {k: v for k, v in par_settings.items() if k != "exudyn_realtime_factor"} == \
           {k: v for k, v in ser_settings.items() if k != "exudyn_realtime_factor"}
