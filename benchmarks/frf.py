"""Benchmark: structured MASV frequency response vs python-control's ``frequency_response``.

8 actuators, 4 engines, 1000 dynamic modes plus a residual, 1000 frequencies (issue target: at least
200x faster with agreement 1e-9).  Run: ``python benchmarks/frf.py [--modes 1000] [--freqs 1000]
[--dense-freqs 1000]``.  On the same ``StateSpace`` it times

- python-control WITH slycot (``StateSpace.slycot_laub``: ``tb05ad``, Hessenberg form, no
  balancing), at every frequency, and its error against the structured response;
- python-control WITHOUT slycot (its fall-back: one dense solve per frequency), the reference of
  the errors, on ``--dense-freqs`` of the frequencies (every ``k``-th: its time is also given per
  frequency and scaled to the whole grid, marked "scaled").

Errors: largest difference relative to each entry, floored at 1e-3 of that transfer's peak.  It
also reports the structured solve's operation count (modal products, the coupling products and the
bordered LU per frequency, counted from the sizes the solve actually used) and the flops per
second it achieved.
"""
from __future__ import annotations

import argparse
import time

import control
import numpy as np

import masv.frequency as mf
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


def rel_error(H, Href) -> float:
    scale = np.maximum(np.abs(Href), np.abs(Href).max(axis=0, keepdims=True) * 1e-3)
    return float(np.max(np.abs(H - Href) / scale))


def structured_flops(model, f, ins, outs):
    """Run the structured response once more, recording the sizes it used, and return
    ``(flops, sizes)``: real floating-point operations of the dominant kernels (a complex
    multiply-add counts 8), per the whole grid."""
    sizes = {"row_bases": [], "solves": []}
    rb, solve = mf._row_basis, np.linalg.solve

    def row_basis(U, *a, **k):
        out = rb(U, *a, **k)
        sizes["row_bases"].append(out.shape)
        return out

    def lin_solve(A, B):
        sizes["solves"].append((A.shape, B.shape))
        return solve(A, B)

    mf._row_basis, np.linalg.solve = row_basis, lin_solve
    try:
        frequency_response(model, f, ins, outs)
    finally:
        mf._row_basis, np.linalg.solve = rb, solve
    (r_p, _), (r_wv, _), (_, r_v) = sizes["row_bases"][:3]
    r_w = r_p + r_wv
    N, n_in = sizes["solves"][0][0][-1], sizes["solves"][0][1][-1]
    n_r = model.modal.n_rigid
    n_el = int(np.sum(np.arange(model.omega.size) >= n_r))
    n_x = N - n_r - r_w
    per_f = (8 * n_el * r_w * r_v                  # T = g @ Pm: modal sum (complex)
             + 8 * r_w * r_v * (n_x + r_w + n_in)  # T @ [C_v D_vw D_vu]
             + 8 / 3 * N**3 + 8 * N**2 * n_in)     # bordered complex LU and its solves
    return per_f * f.size, {"elastic modes": n_el, "r_w": r_w, "r_v": r_v, "bordered N": N, "port states": n_x}


def main(argv=None):
    ap = argparse.ArgumentParser()
    ap.add_argument("--modes", type=int, default=1000)
    ap.add_argument("--freqs", type=int, default=1000)
    ap.add_argument("--dense-freqs", type=int, default=100,
                    help="frequencies of the no-slycot dense reference (every k-th of the grid)")
    args = ap.parse_args(argv)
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
    flops, sizes = structured_flops(model, f, ins, outs)
    sub = model.ss[[model.ss.output_labels.index(o) for o in outs], [model.ss.input_labels.index(i) for i in ins]]
    print(f"states {model.ss.nstates}, build {t_build:.2f} s; structured response {t_fast:.3f} s; "
          f"python-control with slycot running ...", flush=True)
    t0 = time.perf_counter()
    Hs = np.moveaxis(sub.slycot_laub(2j * np.pi * f), -1, 0)      # what frequency_response calls with slycot
    t_sly = time.perf_counter() - t0
    step = max(1, args.freqs // max(1, args.dense_freqs))
    fd = f[::step]
    print(f"python-control without slycot (dense solve) at {fd.size} frequencies running ...", flush=True)
    no_slycot = control.StateSpace(sub)

    def refuse(*_a, **_k):
        raise ImportError("slycot blocked for the no-slycot reference")

    no_slycot.slycot_laub = refuse            # python-control's own fall-back: a dense solve per frequency
    t0 = time.perf_counter()
    resp = control.frequency_response(no_slycot, 2 * np.pi * fd)
    t_pc_sub = time.perf_counter() - t0
    t_pc = t_pc_sub * f.size / fd.size
    Hc = np.moveaxis(resp.complex, -1, 0)
    err = rel_error(H[::step], Hc)
    err_sly_dense = rel_error(Hs[::step], Hc)
    err_sly = rel_error(Hs, H)
    scaled = "" if fd.size == f.size else f" (measured {t_pc_sub:.2f} s at {fd.size} frequencies, scaled)"
    print(f"modes {args.modes}, frequencies {args.freqs}, 8 in x 8 out")
    print(f"structured (masv.frequency_response):     {t_fast:9.3f} s")
    print(f"python-control with slycot (tb05ad):      {t_sly:9.3f} s   ({t_sly / t_fast:.1f}x the structured time)")
    print(f"python-control without slycot (dense):    {t_pc:9.3f} s{scaled}")
    print(f"speed-up against the dense solve: {t_pc / t_fast:8.1f}x   (target >= 200x)")
    print(f"largest relative difference, structured vs dense: {err:.2e}   (target <= 1e-9)")
    print(f"largest relative difference, slycot vs dense:     {err_sly_dense:.2e}")
    print(f"largest relative difference, slycot vs structured (all frequencies): {err_sly:.2e}")
    print(f"structured solve: {flops / 1e9:.3f} GFlop ({sizes}), {flops / t_fast / 1e9:.2f} GFlop/s achieved")


if __name__ == "__main__":
    import sys

    import results

    raise SystemExit(results.run(main, "frf", "Frequency response: structured MASV solve against python-control"))
