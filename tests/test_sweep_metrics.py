"""The per-sample metrics of a sweep (masv.metrics) from the shared solves agree with the one-loop-
at-a-time formulation that `masv margins` uses:

* every actuator's loop break ``L_j = G_jj - G_jP (I + G_PP)^-1 G_Pj`` from ONE all-loops-broken
  solve equals the response of a port with only loop j broken (``loop_break_response``), and its
  margins equal ``loop_break_margins``;
* the piston notches of every actuator from one multi-input solve equal ``piston_antiresonance_hz``
  actuator by actuator;
* a prepared structured response (frequency-independent part built once) is the plain
  ``port_response`` to the last bit;
* the closed form of the loop-at-a-time identity: ``1 + L_j = 1 / [(I + G)^-1]_jj``.
"""
import numpy as np
import pytest

from masv.analysis import (
    LoopBreaks,
    loop_break_margins,
    loop_break_response,
    piston_antiresonance_hz,
    piston_antiresonances_hz,
)
from masv.frequency import port_response, prepare_port_response
from masv.metrics import NOTCH_BAND_HZ, NOTCH_POINTS, model_metrics
from masv.model import build_masv, loop_port
from masv.params import rs25_reference
from tests.modal_factory import random_modal


@pytest.fixture(scope="module", params=[(3, None), (8, None), (3, 2e-5)])
def model(request):
    seed, beta = request.param
    rng = np.random.default_rng(seed)
    a, _ = rs25_reference()
    # 2 engines, 4 actuators, a few static modes above the cutoff; with beta the static modes are
    # Kelvin-Voigt port states (C = beta K, loaded condensation): LoopBreaks must build the same port
    return build_masv(random_modal(rng, n_engines=2, n_elastic=14), a, cutoff_hz=150.0, structural_beta=beta,
                      condensation="paper" if beta is None else "loaded")


def test_all_loop_breaks_equal_one_loop_at_a_time(model):
    f = np.geomspace(0.05, 500.0, 300)
    lb = LoopBreaks(model)
    for j in range(model.modal.n_actuators):
        ref = loop_break_response(model, j, f)
        np.testing.assert_allclose(lb.response(j, f), ref, rtol=1e-9, atol=1e-12 * np.abs(ref).max())


def test_loop_at_a_time_identity(model):
    """1 + L_j is the reciprocal of the j-th diagonal entry of (I + G)^-1 (Schur complement)."""
    f = np.geomspace(0.1, 100.0, 50)
    lb = LoopBreaks(model)
    G = lb.open_loops(f)
    Minv = np.linalg.inv(np.eye(lb.m) + G)
    for j in range(lb.m):
        np.testing.assert_allclose(1.0 + lb.response(j, f), 1.0 / Minv[:, j, j], rtol=1e-9)


def test_margins_and_notches_equal_the_single_actuator_functions(model):
    lb = LoopBreaks(model)
    notches = piston_antiresonances_hz(model, band_hz=NOTCH_BAND_HZ, n=NOTCH_POINTS)
    found = 0
    for j in range(model.modal.n_actuators):
        a, b = lb.margins(j), loop_break_margins(model, j)
        for k in ("gain_margin_db", "phase_crossover_hz", "phase_margin_deg", "gain_crossover_hz"):
            x, y = getattr(a, k), getattr(b, k)
            assert (np.isnan(x) and np.isnan(y)) or x == pytest.approx(y, rel=1e-9, abs=1e-9), (j, k, x, y)
        found += np.isfinite(a.phase_margin_deg)
        # the minimum of a smooth |G| fixes its place only to about sqrt(eps) relative: a rounding-level
        # change of |G| moves it by ~1e-8 (V2's antiresonance tolerance is 3e-2)
        ref = piston_antiresonance_hz(model, j, band_hz=NOTCH_BAND_HZ, n=NOTCH_POINTS)
        assert (np.isnan(ref) and np.isnan(notches[j])) or notches[j] == pytest.approx(ref, rel=1e-6)
    assert found                                   # the comparison saw real crossovers
    m = model_metrics(model)
    assert m.least_phase_margin_deg == pytest.approx(min(loop_break_margins(model, j).phase_margin_deg
                                                         for j in range(model.modal.n_actuators)), rel=1e-9)


def test_prepared_port_response_is_the_plain_one_bit_for_bit(model):
    port = loop_port(model, 1)
    m = model.modal.n_actuators
    ins, outs = [port.n_ext_in - m + 1, 0], [port.n_ext_out - m + 1, 2]
    s = 2j * np.pi * np.geomspace(0.1, 300.0, 333)          # more than one block of 128
    ev = prepare_port_response(model, port, ins, outs)
    assert np.array_equal(ev(s), port_response(model, port, s, ins, outs))
    assert np.array_equal(ev(s[7:8]), port_response(model, port, s[7:8], ins, outs))


def test_eigen_bracketing_grid_gives_the_margins_of_the_structured_grid(model, monkeypatch):
    """The margin grid from one eigendecomposition only brackets the crossings: the margins are
    the structured grid's to the last bit, and a refused eigen grid falls back to it."""
    lb = LoopBreaks(model)
    eig = [lb.margins(j) for j in range(lb.m)]
    assert lb.grid_method == "eigen"
    ref = LoopBreaks(model)
    monkeypatch.setattr(ref, "eigen_grid", lambda f: None)
    assert [ref.margins(j) for j in range(ref.m)] == eig and ref.grid_method == "structured"
