"""Benchmark: structured MASV frequency response vs python-control's dense ``frequency_response``.

8 actuators, 4 engines, 1000 dynamic modes plus a residual, 1000 frequencies (issue target: at least
200x faster with agreement 1e-9).  Run: ``python benchmarks/frf.py [--modes 1000] [--freqs 1000]``.
Prints both times, the ratio and the largest relative difference (relative to each entry, floored
at 1e-3 of that transfer's peak).
"""
from __future__ import annotations

import argparse
import time

import control
import numpy as np

from masv.frequency import frequency_response
from masv.model import build_masv
from masv.modal_data import EngineModal, ModalData
from masv.params import rs25_reference


def synthetic_modal(n_modes: int, seed: int = 0) -> ModalData:
    rng = np.random.default_rng(seed)
    n_e, m = 4, 8
    n_el = n_modes - 2 * n_e
    omega = np.concatenate([np.zeros(2 * n_e), np.sort(rng.uniform(2 * np.pi * 3, 2 * np.pi * 400, n_el))])
    gamma = rng.normal(size=(n_modes, m)) * 0.01
    gamma[:2 * n_e] = np.kron(np.eye(n_e), np.eye(2)) @ np.eye(2 * n_e, m) * 0.0079
    engines = []
    for e in range(n_e):
        pb = rng.normal(size=(3, n_modes)) * 0.002
        pb[:, :2 * n_e] = 0
        pb[1, 2 * e], pb[0, 2 * e + 1] = 0.0105, 0.0105
        engines.append(EngineModal(f"E{e + 1}", pb, rng.normal(size=(3, n_modes)) * 1e-4, rng.normal(size=(3, n_modes)) * 1e-4,
                                   3400.0, [0, 0, -1.2], 1.86e6, [0, 0, 1.0], [[0, 1.0], [1.0, 0], [0, 0]],
                                   np.diag([1e4, 1e4, 0]), np.diag([1e3, 1e3, 0])))
    X = rng.normal(size=(m, m)) * 1e-5
    names = [f"E{e + 1}-{ax}" for e in range(n_e) for ax in ("pitch", "yaw")]
    return ModalData(omega, np.full(n_modes, 0.005), gamma, names, [n.split("-")[0] for n in names], engines,
                     X @ X.T * 1e-3 + np.eye(m) * 1e-9, rng.normal(size=(n_e, 3, m)) * 1e-10)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--modes", type=int, default=1000)
    ap.add_argument("--freqs", type=int, default=1000)
    args = ap.parse_args()
    md = synthetic_modal(args.modes)
    a, _ = rs25_reference()
    t0 = time.perf_counter()
    model = build_masv(md, a)
    t_build = time.perf_counter() - t0
    f = np.geomspace(0.1, 200.0, args.freqs)
    ins = [f"i_c[{n}]" for n in md.actuator_names]
    outs = [f"x_a[{n}]" for n in md.actuator_names]
    t0 = time.perf_counter()
    H = frequency_response(model, f, ins, outs)
    t_fast = time.perf_counter() - t0
    sub = model.ss[[model.ss.output_labels.index(o) for o in outs], [model.ss.input_labels.index(i) for i in ins]]
    print(f"states {model.ss.nstates}, build {t_build:.2f} s; structured response {t_fast:.3f} s; "
          f"python-control frequency_response running ...", flush=True)
    t0 = time.perf_counter()
    resp = control.frequency_response(sub, 2 * np.pi * f)
    t_pc = time.perf_counter() - t0
    Hc = np.moveaxis(resp.complex, -1, 0)
    scale = np.maximum(np.abs(Hc), np.abs(Hc).max(axis=0, keepdims=True) * 1e-3)
    err = np.max(np.abs(H - Hc) / scale)
    print(f"modes {args.modes}, frequencies {args.freqs}, 8 in x 8 out")
    print(f"structured (masv.frequency_response): {t_fast:9.3f} s")
    print(f"python-control frequency_response:    {t_pc:9.3f} s")
    print(f"speed-up: {t_pc / t_fast:8.1f}x   (target >= 200x)")
    print(f"largest relative difference: {err:.2e}   (target <= 1e-9)")


if __name__ == "__main__":
    main()
