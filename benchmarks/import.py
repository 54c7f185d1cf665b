"""Import benchmark: a large Nastran model (bulk data + OP4 MGG/KGG) in, modes to 100 Hz and the
exact residual flexibility out.

The model is a real FE model: the core-stage thrust structure from ``build_structure`` at a fine
``maxh`` (Tet10, NGSolve), written with pyyeti's writers (``write_nastran``: GRID*/CTETRA cards,
OP4 double-precision bigmat in the g-set, 6 per grid) in in-lbf-s.  Timed: ``import_model``
(bulk + OP4 read, units, DoF map, rigid-body and inertia checks) and
``compute_modal_data(f_max_hz=100, residual=True)``; peak memory is the process's max RSS.

Run: ``PYTHONPATH=. python benchmarks/import.py [--maxh 0.12]``.  Core stage (grading 0.5): maxh 0.25 m ->
20,202 DoF, 0.12 m -> 64,692 DoF, 0.08 m -> 202,980 DoF (DoF ~ maxh^-3).  The figures are recorded
in ``benchmarks/RESULTS.md`` (section ``import``) by the run itself (``benchmarks/results.py``).
The timed part runs in a child process (its peak RSS is its own, not the mesher's).
"""
from __future__ import annotations

import argparse
import resource
import subprocess
import sys
import tempfile
import time

from fem_models.io.assemble import import_model
from fem_models.io.writers import write_nastran
from fem_models.modes import compute_modal_data
from fem_models.structures import build_structure
from verification.cases import load_case


def rss_gb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0 ** 2


def import_stages(d: str, hw) -> dict:
    """The stages of ``import_model`` for a Nastran interface, timed one by one (no profiler: its
    per-call overhead inflates pyyeti's Python card loop several times)."""
    from fem_models.io.assemble import build_mesh, check_rigid_body, check_semidefinite, held_dofs
    from fem_models.io.interface import load_interface
    from fem_models.io.nastran import read_bulk, read_matrices, translational_dofs

    t = {}
    interface = load_interface(f"{d}/interface.toml")
    t0 = time.perf_counter()
    b = read_bulk(interface.model["bulk"])
    t["bulk data (pyyeti rdcards/rdgrids)"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    M, K = read_matrices(interface.model["matrices"], interface.names["mass"], interface.names["stiffness"])
    t["OP4 M, K"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    M, K, _ = translational_dofs(b.ids, M, K)
    t["g-set -> translations"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    mesh = build_mesh(interface, b.ids, b.xyz, b.elements, M, K, next(iter(b.materials.values())), None, {}, hw)
    t["faces, patches, units + both checks"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    check_rigid_body(mesh.K, mesh.nodes)
    t["  of which rigid-body check K r"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    check_semidefinite(mesh.K, held_dofs(mesh.nodes, mesh.node_sets["clamp"].nodes, interface.boundary), mesh.M,
                       boundary=interface.boundary)
    t["  of which semi-definite check (PARDISO inertia)"] = time.perf_counter() - t0
    return t


def read_and_solve(d: str, case: str) -> None:
    """The timed part, in its own process so that its peak RSS is its own."""
    hw = load_case(case).hardware
    t0 = time.perf_counter()
    back = import_model(f"{d}/interface.toml", hardware=hw)
    t_import = time.perf_counter() - t0
    rss_import = rss_gb()
    print(f"import (bulk + OP4 + units + rigid-body and inertia checks): {back.n_dofs} DoF in {t_import:.1f} s "
          f"(peak RSS {rss_import:.2f} GB)")
    for label, dt in import_stages(d, hw).items():
        print(f"  {label:40s} {dt:7.2f} s")
    t0 = time.perf_counter()
    md = compute_modal_data(back, hw, f_max_hz=100.0, zeta=0.0, residual=True)
    t_modes = time.perf_counter() - t0
    pv = md.provenance
    print(f"modes to 100 Hz + exact residual: {md.omega.size} modes (highest {md.omega[-1] / 6.283185307179586:.1f} Hz) "
          f"in {t_modes:.1f} s (eigensolution {float(pv.get('t_eigen_s', 'nan')):.1f} s, residual "
          f"{float(pv.get('t_residual_s', 'nan')):.1f} s, system assembly the rest)")
    print(f"import + modes + residual: {t_import + t_modes:.1f} s (target < 120 s); peak RSS {rss_gb():.2f} GB "
          f"(target < 8 GB)")
    with open("/proc/loadavg") as fh:
        print(f"/proc/loadavg at the end: {fh.read().split()[:3]}")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--maxh", type=float, default=0.12, help="mesh size of the written model, m")
    ap.add_argument("--case", default="core-stage-ambient")
    ap.add_argument("--read", help=argparse.SUPPRESS)     # internal: the timed child process
    args = ap.parse_args(argv)
    if args.read:
        read_and_solve(args.read, args.case)
        return
    hw = load_case(args.case).hardware
    t0 = time.perf_counter()
    mesh = build_structure(hw, maxh=args.maxh)
    t_mesh = time.perf_counter() - t0
    with tempfile.TemporaryDirectory() as d:
        t0 = time.perf_counter()
        paths = write_nastran(mesh, d, units="in-lbf-s")
        t_write = time.perf_counter() - t0
        size = sum(p.stat().st_size for p in paths.values()) / 1e6
        print(f"model: {args.case} maxh {args.maxh} m: {mesh.n_dofs} DoF, M nnz {mesh.M.nnz}, K nnz {mesh.K.nnz}; "
              f"mesh + assembly {t_mesh:.1f} s; write bulk + OP4 (in-lbf-s) {t_write:.1f} s, {size:.0f} MB", flush=True)
        child = subprocess.run([sys.executable, __file__, "--read", d, "--case", args.case], check=True,
                               stdout=subprocess.PIPE, text=True)
        print(child.stdout, end="")


if __name__ == "__main__":
    import results

    raise SystemExit(results.run(main, None if "--read" in sys.argv else "import",
                                 "Import: a large Nastran model in, modes to 100 Hz and the exact residual out"))
