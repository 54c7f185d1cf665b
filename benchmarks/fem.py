"""FEM benchmark: DoF, eigen-solution time and memory for default and fine core_stage meshes;
exact residual (one factorisation) vs summing computed modes for K_s (time and accuracy).

Size sweep (``--sweep``): the core stage at four mesh sizes up to at least 200,000 FE DoF, each
size in its own process (so its peak memory is its own max RSS): DoF, mesh and assembly time, the
modes to 100 Hz (``compute_modal_data(f_max_hz=100)``) with the exact residual, time and peak
memory per size, and the fitted growth exponent ``t ~ DoF^p`` (least squares in log-log) of each
phase.  Target: the 200,000-DoF model under 90 s and 8 GB.

The figures are recorded in ``benchmarks/RESULTS.md`` (sections ``fem`` and ``fem-sweep``) by the
run itself (``benchmarks/results.py``).

Run: python benchmarks/fem.py [--fine-maxh 0.2] [--modes 200]
     python benchmarks/fem.py --sweep [--sweep-maxh 0.2 0.14 0.11 0.082] [--out sweep.json]
"""
from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import time
import tracemalloc

import numpy as np

from fem_models.configs import load_config
from fem_models.modes import compute_modal_data, rigid_basis, rigid_frequencies_hz, residual_flexibility, solve_modes
from fem_models.structures import build_structure
from fem_models.system import assemble_system


def rss_mb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def build_timed(maxh: float):
    """The core-stage hardware, its mesh at ``maxh`` and FE system, with the time (s) of each."""
    hw = load_config("core-stage-ambient")
    t0 = time.perf_counter()
    mesh = build_structure(hw, maxh=maxh)
    t_mesh = time.perf_counter() - t0
    t0 = time.perf_counter()
    system = assemble_system(mesh, hw)
    return hw, mesh, system, t_mesh, time.perf_counter() - t0


def run(maxh, n_modes_list):
    hw, mesh, system, t_mesh, t_sys = build_timed(maxh)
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


#: Mesh sizes of the sweep (m): 25,671, 57,852, 99,069 and 202,980 FE DoF on the core stage
#: (0.082 m gave 192,573, below the 200,000 of the target: ``estimate_mesh`` said 203,208).
SWEEP_MAXH = (0.2, 0.14, 0.11, 0.08)
#: Modes kept: every mode up to this frequency (Hz).
SWEEP_F_MAX_HZ = 100.0
#: Target at 200,000 DoF.
TARGET_S, TARGET_GB, TARGET_DOFS = 90.0, 8.0, 200_000


def one_size(maxh: float) -> dict:
    """One size of the sweep, in this process: the figures as a dict (printed as JSON by the child)."""
    from fem_models.structures import estimate_mesh

    hw, mesh, system, t_mesh, t_sys = build_timed(maxh)
    t0 = time.perf_counter()
    md = compute_modal_data(system, f_max_hz=SWEEP_F_MAX_HZ, residual=True)
    t_md = time.perf_counter() - t0
    nr = md.n_rigid
    C_exact = np.diag(md.R_res + md.gamma[nr:].T @ (md.gamma[nr:] / md.omega[nr:, None] ** 2))
    return {"maxh": maxh, "fe_dofs": int(mesh.n_dofs), "system_dofs": int(system.n_dofs),
            "estimated_dofs": int(estimate_mesh(hw, maxh).n_dofs), "estimated_gb": estimate_mesh(hw, maxh).bytes / 1e9,
            "modes": int(md.n_modes), "highest_mode_hz": float(md.frequencies_hz[-1]),
            "mesh_s": t_mesh, "assembly_s": t_sys, "modal_s": t_md,
            "eigen_s": float(md.provenance["t_eigen_s"]), "residual_s": float(md.provenance["t_residual_s"]),
            "total_s": t_mesh + t_sys + t_md, "peak_rss_gb": rss_mb() / 1024.0,
            "K_s_MN_per_m": [float(x) for x in 1e-6 / C_exact],
            "pendulum_hz": [float(x) for x in rigid_frequencies_hz(md, [a.params.K_ac for a in hw.actuators])[0]]}


def growth_exponent(n, t) -> float:
    """Least-squares slope of log t against log n."""
    return float(np.polyfit(np.log(np.asarray(n, float)), np.log(np.asarray(t, float)), 1)[0])


def sweep(maxhs, out=None) -> list:
    rows = []
    for h in maxhs:
        t0 = time.perf_counter()
        p = subprocess.run([sys.executable, __file__, "--one", repr(h)], capture_output=True, text=True, check=False,
                           env={**os.environ, "PYTHONPATH": os.pathsep.join(sys.path)})
        if p.returncode != 0:
            print(f"maxh {h}: failed after {time.perf_counter() - t0:.0f} s (exit {p.returncode}): "
                  f"{p.stderr.strip().splitlines()[-1] if p.stderr.strip() else ''}")
            continue
        r = json.loads(p.stdout.strip().splitlines()[-1])
        rows.append(r)
        print(f"maxh {h}: {r['fe_dofs']} FE DoF, {r['total_s']:.1f} s, {r['peak_rss_gb']:.2f} GB", flush=True)
    print(f"\n1-min load {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores (times are wall clock)")
    print("| maxh m | FE DoF (estimate) | modes to 100 Hz | mesh s | assembly s | eigen s | exact residual s | "
          "total s | peak RSS GB | K_s[0] MN/m | pendulum[0] Hz |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        print(f"| {r['maxh']:g} | {r['fe_dofs']} ({r['estimated_dofs']}) | {r['modes']} ({r['highest_mode_hz']:.1f} Hz) | "
              f"{r['mesh_s']:.1f} | {r['assembly_s']:.1f} | {r['eigen_s']:.1f} | {r['residual_s']:.1f} | "
              f"{r['total_s']:.1f} | {r['peak_rss_gb']:.2f} | {r['K_s_MN_per_m'][0]:.4f} | {r['pendulum_hz'][0]:.4f} |")
    if len(rows) >= 2:
        n = [r["fe_dofs"] for r in rows]
        print("growth exponents t ~ DoF^p: " + ", ".join(
            f"{k} {growth_exponent(n, [max(r[k + '_s'], 1e-3) for r in rows]):.2f}"
            for k in ("mesh", "assembly", "eigen", "residual", "total"))
              + f"; memory {growth_exponent(n, [r['peak_rss_gb'] for r in rows]):.2f}")
        big = max(rows, key=lambda r: r["fe_dofs"])
        ok = big["fe_dofs"] >= TARGET_DOFS and big["total_s"] <= TARGET_S and big["peak_rss_gb"] <= TARGET_GB
        print(f"target at {TARGET_DOFS} DoF: under {TARGET_S:.0f} s and {TARGET_GB:.0f} GB; largest size "
              f"{big['fe_dofs']} DoF: {big['total_s']:.1f} s ({big['total_s'] / TARGET_S:.2f} of the time target), "
              f"{big['peak_rss_gb']:.2f} GB ({big['peak_rss_gb'] / TARGET_GB:.2f} of the memory target): "
              + ("met" if ok else "NOT met"))
    if out:
        from masv.files import atomic_write_text
        atomic_write_text(out, json.dumps(rows, indent=2))
    return rows


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--fine-maxh", type=float, default=0.2)
    ap.add_argument("--modes", type=int, nargs="*", default=[50, 200, 800])
    ap.add_argument("--sweep", action="store_true", help="the size sweep instead of the default/fine comparison")
    ap.add_argument("--sweep-maxh", type=float, nargs="+", default=list(SWEEP_MAXH))
    ap.add_argument("--one", type=float, default=None, help=argparse.SUPPRESS)
    ap.add_argument("--out", default=None)
    args = ap.parse_args(argv)
    if args.one is not None:
        print(json.dumps(one_size(args.one)))
        return
    if args.sweep:
        sweep(args.sweep_maxh, args.out)
        return
    run(load_config("core-stage-ambient").structure.maxh, args.modes)
    run(args.fine_maxh, args.modes[:2])


if __name__ == "__main__":
    import results

    argv = sys.argv[1:]
    name = None if "--one" in argv else ("fem-sweep" if "--sweep" in argv else "fem")
    title = ("FEM size sweep: the core stage to 200,000 DoF, modes to 100 Hz + exact residual" if name == "fem-sweep"
             else "FEM: default and fine core-stage meshes, exact residual against summed modes")
    raise SystemExit(results.run(main, name, title, argv))
