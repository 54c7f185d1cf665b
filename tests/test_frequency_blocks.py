"""The sweep's working-set reductions in ``masv.frequency`` change no number:

* the modal sum of :func:`eigen_frequency_response` in L2-sized frequency blocks equals the
  dense solve ``C (sI - A)^-1 B + D`` and does not depend on the block size;
* the single-frequency path of a prepared structured response (what a root search calls) equals
  the same frequency evaluated inside a block, and the plain ``port_response``.
"""
import numpy as np
import pytest

import masv.frequency as fr
from masv.frequency import dense_frequency_response, eigen_frequency_response, port_response, prepare_port_response
from masv.model import build_masv, loop_port
from masv.params import rs25_reference
from tests.modal_factory import random_modal


def _stable_system(rng, n=40, m=3, p=4):
    lam = -rng.uniform(0.05, 2.0, n // 2) * 2 * np.pi + 1j * rng.uniform(0.5, 200.0, n // 2) * 2 * np.pi
    A = np.zeros((n, n))
    for k, l in enumerate(lam):                      # real 2x2 blocks, then a random similarity
        A[2 * k:2 * k + 2, 2 * k:2 * k + 2] = [[l.real, l.imag], [-l.imag, l.real]]
    T = rng.standard_normal((n, n)) + 3 * np.eye(n)
    A = T @ A @ np.linalg.inv(T)
    return A, rng.standard_normal((n, m)), rng.standard_normal((p, n)), rng.standard_normal((p, m))


@pytest.mark.parametrize("block_bytes", [16 * 40, 16 * 40 * 7, 256 * 1024, 1 << 30])
def test_blocked_modal_sum_equals_the_dense_solve_for_any_block(monkeypatch, block_bytes):
    rng = np.random.default_rng(5)
    A, B, C, D = _stable_system(rng)
    f = np.geomspace(0.1, 300.0, 1001)               # 1001: the last block is partial
    ref = dense_frequency_response(A, B, C, D, f)
    monkeypatch.setattr(fr, "MODAL_BLOCK_BYTES", block_bytes)
    H, info = eigen_frequency_response(A, B, C, D, f)
    assert info["method"] == "eigen"
    np.testing.assert_allclose(H, ref, rtol=1e-8, atol=1e-10 * np.abs(ref).max())
    monkeypatch.setattr(fr, "MODAL_BLOCK_BYTES", 1 << 30)
    H1, _ = eigen_frequency_response(A, B, C, D, f)
    np.testing.assert_allclose(H, H1, rtol=1e-13, atol=1e-14 * np.abs(H1).max())


def test_single_frequency_path_equals_the_block_path():
    rng = np.random.default_rng(11)
    a, _ = rs25_reference()
    model = build_masv(random_modal(rng, n_engines=2, n_elastic=14), a, cutoff_hz=150.0)
    port = loop_port(model, 1)
    ins, outs = [port.n_ext_in - 1], [port.n_ext_out - 1]
    ev = prepare_port_response(model, port, ins, outs)
    f = np.geomspace(0.05, 500.0, 37)
    s = 2j * np.pi * f
    grid = ev(s)
    one = np.array([ev(np.array([x]))[0] for x in s])
    np.testing.assert_allclose(one, grid, rtol=1e-13, atol=1e-15 * np.abs(grid).max())
    ref = port_response(model, port, s, ins, outs)
    np.testing.assert_allclose(one, ref, rtol=1e-13, atol=1e-15 * np.abs(ref).max())
