"""Worker processes of a run (issue 12, ``verification.workers``): a step computed in a spawned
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


@pytest.mark.slow
def test_fe_checks_in_a_worker_are_bit_identical():
    hw = load_case_file(case_path("single-engine")).hardware
    here = fem.fe_checks(hw)
    there = workers.Pending(fem.fe_checks, hw).result()
    assert _rows(there) == _rows(here) and len(here.checks) >= 4
    assert [f.text if hasattr(f, "text") else f for f in there.findings] == \
           [f.text if hasattr(f, "text") else f for f in here.findings]


@pytest.mark.slow
def test_step_simulation_in_a_worker_is_bit_identical():
    """The worker builds a fresh Exudyn model from the pickled inputs; the main process simulates
    the model it built (and linearised) itself: the same time histories, bit for bit."""
    from verification.formulations import build

    case = load_case_file(case_path("single-engine"))
    st = dataclasses.replace(case.settings(True), step_duration=0.02)
    f = build(case, st)
    pending = time_response.start_step_simulation(f)
    assert pending is not None
    there = pending.result()
    here = time_response.step_simulation(f.exudyn, f.hardware, st)
    for k in ("x_a", "f", "x_i", "beta_pitch", "beta_yaw"):
        for name, v in getattr(here, k).items():
            np.testing.assert_array_equal(getattr(there, k)[name], v)
    np.testing.assert_array_equal(there.time, here.time)
