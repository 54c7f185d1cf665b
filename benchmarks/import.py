"""Import benchmark: a large Nastran model (bulk data + OP4 MGG/KGG) in, modes to 100 Hz and the
exact residual flexibility out.

The model is a real FE model: the core-stage thrust structure from ``build_structure`` at a fine
``maxh`` (Tet10, NGSolve), written with pyyeti's writers (``write_nastran``: GRID*/CTETRA cards,
OP4 double-precision bigmat in the g-set, 6 per grid) in in-lbf-s.  Timed: ``import_model``
(bulk + OP4 read, units, DoF map, rigid-body and inertia checks) and
``compute_modal_data(f_max_hz=100, residual=True)``; peak memory is the process's max RSS.

Run: ``python benchmarks/import.py [--maxh 0.12]`` (maxh 0.12 m gives about 2e5 DoF).
The machine has 2 cores shared with other jobs: times are upper bounds of an idle machine's.
"""
from __future__ import annotations

import argparse
import resource
import tempfile
import time

from fem_models.io.assemble import import_model
from fem_models.io.writers import write_nastran
from fem_models.modes import compute_modal_data
from fem_models.structures import build_structure
from verification.cases import load_case


def rss_gb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0 ** 2


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--maxh", type=float, default=0.12, help="mesh size of the written model, m")
    ap.add_argument("--case", default="core-stage-ambient")
    args = ap.parse_args(argv)
    hw = load_case(args.case).hardware
    t0 = time.perf_counter()
    mesh = build_structure(hw, maxh=args.maxh)
    t_mesh = time.perf_counter() - t0
    with tempfile.TemporaryDirectory() as d:
        t0 = time.perf_counter()
        write_nastran(mesh, d, units="in-lbf-s")
        t_write = time.perf_counter() - t0
        rss_before = rss_gb()
        t0 = time.perf_counter()
        back = import_model(f"{d}/interface.toml", hardware=hw)
        t_import = time.perf_counter() - t0
    t0 = time.perf_counter()
    md = compute_modal_data(back, hw, f_max_hz=100.0, zeta=0.0, residual=True)
    t_modes = time.perf_counter() - t0
    print(f"model: {args.case} maxh {args.maxh} m: {mesh.n_dofs} DoF, M nnz {mesh.M.nnz}, K nnz {mesh.K.nnz} "
          f"(mesh + assembly {t_mesh:.1f} s, write bulk + OP4 {t_write:.1f} s; max RSS before import {rss_before:.2f} GB)")
    print(f"import (bulk + OP4 + checks): {t_import:.1f} s")
    print(f"modes to 100 Hz + exact residual: {md.omega.size} modes in {t_modes:.1f} s")
    print(f"import + modes + residual: {t_import + t_modes:.1f} s (target < 120 s); peak RSS {rss_gb():.2f} GB (target < 8 GB)")


if __name__ == "__main__":
    main()
