"""FEM benchmark: DoF, eigen-solution time and memory for default and fine core_stage meshes;
exact residual (one factorisation) vs summing computed modes for K_s (time and accuracy).

Run: python benchmarks/fem.py [--fine-maxh 0.2] [--modes 200]
"""
from __future__ import annotations

import argparse
import resource
import time
import tracemalloc

import numpy as np

from fem_models.configs import load_config
from fem_models.modes import compute_modal_data, rigid_basis, rigid_frequencies_hz, residual_flexibility, solve_modes
from fem_models.structures import build_structure
from fem_models.system import assemble_system


def rss_mb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def run(maxh, n_modes_list):
    hw = load_config("core-stage-ambient")
    t0 = time.perf_counter()
    mesh = build_structure(hw, maxh=maxh)
    t_mesh = time.perf_counter() - t0
    t0 = time.perf_counter()
    system = assemble_system(mesh, hw)
    t_sys = time.perf_counter() - t0
    print(f"\n== core_stage maxh={maxh}: mesh DoF {mesh.n_dofs}, system DoF {system.n_dofs}; "
          f"mesh+assembly {t_mesh:.2f} s, coupling {t_sys:.2f} s")
    tracemalloc.start()
    t0 = time.perf_counter()
    md = compute_modal_data(system, n_modes=30)
    t_md = time.perf_counter() - t0
    peak = tracemalloc.get_traced_memory()[1] / 2**20
    tracemalloc.stop()
    print(f"compute_modal_data(30 modes + residual): {t_md:.2f} s (eigen {md.provenance['t_eigen_s']} s, "
          f"residual {md.provenance['t_residual_s']} s), python peak {peak:.0f} MB, max RSS {rss_mb():.0f} MB")
    fp, fl = rigid_frequencies_hz(md, [a.params.K_ac for a in hw.actuators])
    print(f"pendulum {np.round(fp, 3)} Hz\nload resonance {np.round(fl, 3)} Hz")
    nr = md.n_rigid
    C_exact = np.diag(md.R_res + md.gamma[nr:].T @ (md.gamma[nr:] / md.omega[nr:, None] ** 2))
    Ks_exact = 1 / C_exact
    print(f"exact K_s (one LU) [MN/m]: {np.round(Ks_exact / 1e6, 3)}")
    for k in n_modes_list:
        if k >= system.n_dofs - 2:
            continue
        t0 = time.perf_counter()
        w2, V = solve_modes(system, k)
        t_k = time.perf_counter() - t0
        g = V[:, nr:].T @ system.B
        Ks = 1 / np.sum(g**2 / w2[nr:, None], axis=0)
        err = np.max(np.abs(Ks - Ks_exact) / Ks_exact)
        print(f"  sum of {k:5d} modes (up to {np.sqrt(w2[-1]) / 2 / np.pi:8.1f} Hz): {t_k:7.2f} s, "
              f"max K_s error vs exact {err * 100:.3f} %")
    t0 = time.perf_counter()
    rows = np.zeros((system.n_dofs, 0))
    residual_flexibility(system, rigid_basis(system), rows)
    print(f"exact residual alone (LU + solves): {time.perf_counter() - t0:.2f} s")


def main():
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--fine-maxh", type=float, default=0.2)
    ap.add_argument("--modes", type=int, nargs="*", default=[50, 200, 800])
    args = ap.parse_args()
    run(load_config("core-stage-ambient").structure.maxh, args.modes)
    run(args.fine_maxh, args.modes[:2])


if __name__ == "__main__":
    main()
