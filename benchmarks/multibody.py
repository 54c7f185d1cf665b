"""Benchmark of the Exudyn TVC model: build time, simulated seconds per wall second, step accuracy.

For single_engine and core_stage (fem_models configs "single-engine", "core-stage-ambient"): build
(mesh + Craig-Bampton + assembly), then a 0.1 mA small step on the first actuator simulated at
h = 1e-3 s, at ``suggest_step(f_valve)`` (20 steps per period of the fastest mode of interest, the
servovalve, 80 Hz -> 6.25e-4 s) and at 1e-4 s, each compared with h = 2.5e-5 s (RMS of the stroke
difference over its peak).  Prints a table (wall s, simulated s per wall s, ms per step, Newton
iterations and Jacobian evaluations per run, error) and the JSON record.
Uses the fast Exudyn module (``sys.exudynFast = True`` before importing exudyn).

``--solver-sweep``: on core-stage-ambient at h = 1e-4 s, each of Exudyn's solver
settings in :data:`SOLVER_VARIANTS` (and Craig-Bampton mode counts ``--sweep-modes``) against the
default of ``multibody.simulate``: wall and CPU time, simulated s per wall s and per CPU s, Newton
iterations and Jacobians, the stroke error against h = 2.5e-5 s (same settings) and the largest
stroke difference from the default settings' run (fraction of peak).

Both structure bodies (``--bodies ffrf linear``, the default): the FFRF body and the linear
constant-matrix body of :mod:`multibody.linear_body` (clamped RBE2), each with its rate per wall and
per CPU second (CPU of the solver call only), their ratio to the pre-issue-12 baseline, the stroke
error against h = 2.5e-5 s, and the linear body's stroke against the FFRF body's.
``--profile``: cProfile of one simulation (C++ solver against the actuators' Python user functions).

Usage: python benchmarks/multibody.py [--t-end 0.3] [--cases single-engine core-stage-ambient] [--out file.json]
       python benchmarks/multibody.py --profile --cases core-stage-ambient --bodies linear [--t-end 0.1]
       python benchmarks/multibody.py --solver-sweep [--t-end 0.1] [--sweep-modes 10 40]
"""
from __future__ import annotations

import argparse
import json
import os
import sys
import time

sys.exudynFast = True
import results  # noqa: E402  (benchmarks/results.py, before this directory leaves sys.path)
# this file is named like the package: drop its own directory so `import multibody` finds the package
from pathlib import Path  # noqa: E402
sys.path = [p for p in sys.path if Path(p or ".").resolve() != Path(__file__).resolve().parent]

import numpy as np  # noqa: E402

from fem_models.configs import load_config  # noqa: E402
from fem_models.structures import build_structure  # noqa: E402
from masv.files import atomic_write_text  # noqa: E402
from multibody.exudyn_model import build_exudyn_model  # noqa: E402
from multibody.simulate import simulate, suggest_step  # noqa: E402


#: Core-stage simulated seconds per wall second at h = 1e-4 s: the target and the figure
#: before it (idle machine), with the stroke error against h = 2.5e-5 s then (fraction of peak).
TARGET_RATE, BASELINE_RATE, BASELINE_ERR = 0.1, 0.025, 2e-4


def run_case(name: str, t_end: float, n_modes: int, steps=(1e-3, None, 1e-4), h_ref=2.5e-5, body: str = "ffrf") -> dict:
    """``None`` in ``steps`` is ``suggest_step`` of the fastest servovalve (omega_v / 2 pi); ``body``
    the structure body (``build_exudyn_model(structure_body=...)``).  Each run's error is against
    the same body's run at ``h_ref``."""
    hw = load_config(name)
    t0 = time.perf_counter()
    mesh = build_structure(hw)
    model = build_exudyn_model(mesh, hw, n_modes=n_modes, structure_body=body)
    build = time.perf_counter() - t0
    a0 = hw.actuator_names[0]
    cmd = {a0: lambda t: 1e-4}
    f_valve = max(a.params.omega_v for a in hw.actuators) / (2 * np.pi)
    h_suggest = suggest_step(f_valve)
    ref = simulate(model, cmd, t_end, h_ref)
    out = {"case": name, "body": body, "fe_nodes": model.metadata["n_fe_nodes"],
           "cb_modes": model.metadata["n_modes_total"], "build_s": build, "t_end": t_end, "h_ref": h_ref,
           "h_suggest": h_suggest, "f_valve_hz": f_valve, "ref_wall_s": ref.wall_time, "runs": [],
           "ref_time": ref.time.tolist(), "ref_x_a": (ref.x_a[a0] - ref.x_a[a0][0]).tolist()}
    for h in steps:
        h = h_suggest if h is None else h
        r = simulate(model, cmd, t_end, h)
        # compare at common times (interpolate the reference: h need not be a multiple of h_ref)
        xr = np.interp(r.time, ref.time, ref.x_a[a0]) - ref.x_a[a0][0]
        x = r.x_a[a0] - r.x_a[a0][0]
        err = float(np.sqrt(np.mean((x - xr)**2)) / np.abs(xr).max())
        cpu = r.metadata["cpu_s"]
        out["runs"].append({"h": h, "wall_s": r.wall_time, "cpu_s": cpu, "sim_s_per_wall_s": r.realtime_factor,
                            "sim_s_per_cpu_s": float(r.time[-1] - r.time[0]) / cpu if cpu > 0 else float("inf"),
                            "ms_per_step": 1e3 * r.wall_time / r.metadata["steps"],
                            "newton_iterations": r.metadata.get("newton_iterations"),
                            "jacobian_evaluations": r.metadata.get("jacobian_evaluations"),
                            "rms_err_over_peak_x_a": err, "time": r.time.tolist(), "x_a": x.tolist()})
    return out


def profile_case(name: str, t_end: float, n_modes: int, body: str = "linear", h: float = 1e-4) -> dict:
    """cProfile of one simulation: the share of Exudyn's C++ solver (``SolveSystem``'s own time)
    and of each Python user function of the actuators (spring force, ODE1 right-hand side)."""
    import cProfile
    import pstats

    hw = load_config(name)
    model = build_exudyn_model(build_structure(hw), hw, n_modes=n_modes, structure_body=body)
    a0 = hw.actuator_names[0]
    pr = cProfile.Profile()
    pr.enable()
    r = simulate(model, {a0: lambda t: 1e-4}, t_end, h)
    pr.disable()
    st = pstats.Stats(pr).stats
    total = sum(v[2] for v in st.values())                 # tottime of every function: the profiled run
    rows = {}
    for (file, line, fn), (_cc, nc, tt, ct, _callers) in st.items():
        key = f"{Path(file).name}:{fn}" if file != "~" else fn
        if fn in ("spring_force", "rhs") or any(k in fn for k in ("SolveSystem", "GetObjectOutput", "GetNodeOutput")):
            rows[key] = {"calls": nc, "own_s": tt, "cumulative_s": ct}
    return {"case": name, "body": body, "h": h, "t_end": t_end, "profiled_s": total, "wall_s": r.wall_time,
            "functions": rows}


def solver_variants():
    """``{label: solver_settings}`` of the sweep (``multibody.simulate``'s defaults first)."""
    import exudyn as exu

    ti = "timeIntegration."
    return {
        "default (dense LU, modified Newton, 1 Jacobian per run, rho_inf 0.9)": {},
        "EigenSparse linear solver": {"linearSolver.solverType": exu.LinearSolverType.EigenSparse},
        "computeLoadsJacobian = 0": {ti + "computeLoadsJacobian": 0},
        "sensors every 4th step": {"solution.sensors.writePeriod": 4e-4},
        "trapezoidal (rho_inf = 1)": {ti + "generalizedAlpha.spectralRadius": 1.0},
        "no initial accelerations": {ti + "generalizedAlpha.computeInitialAccelerations": False},
        "Newton relative tolerance 1e-5": {ti + "newton.relativeTolerance": 1e-5},
        "maxModifiedNewtonIterations = 3": {ti + "newton.maxModifiedNewtonIterations": 3},
        "Jacobian update every step": {ti + "newton.modifiedNewtonJacUpdatePerStep": True},
        "full Newton": {ti + "newton.useModifiedNewton": False},
        "item-wise numerical differentiation": {ti + "newton.numericalDifferentiation.doSystemWideDifferentiation": False},
        "2 threads": {"parallel.numberOfThreads": 2},
    }


def _stroke(r, a0):
    return r.time, r.x_a[a0] - r.x_a[a0][0]


def solver_sweep(t_end: float, n_modes: int, sweep_modes=(), h=1e-4, h_ref=2.5e-5, name="core-stage-ambient") -> dict:
    """Each solver variant (and Craig-Bampton mode count) on ``name`` at ``h`` (module docstring)."""
    hw = load_config(name)
    mesh = build_structure(hw)
    a0 = hw.actuator_names[0]
    cmd = {a0: lambda t: 1e-4}
    rows, base = [], None

    def measure(model, label, settings, ref):
        c0 = time.process_time()
        r = simulate(model, cmd, t_end, h, solver_settings=settings)
        cpu = time.process_time() - c0            # includes the static equilibrium (outside wall_time)
        t, x = _stroke(r, a0)
        tr, xr = _stroke(ref, a0)
        peak = np.abs(xr).max()
        err = float(np.sqrt(np.mean((x - np.interp(t, tr, xr)) ** 2)) / peak)
        diff = float("nan") if base is None else float(np.abs(x - np.interp(t, *base)).max() / peak)
        return {"variant": label, "cb_coordinates": model.metadata["n_modes_total"], "wall_s": r.wall_time,
                "cpu_s": cpu, "sim_s_per_wall_s": r.realtime_factor, "ms_per_step": 1e3 * r.wall_time / r.metadata["steps"],
                "newton_iterations": r.metadata.get("newton_iterations"),
                "jacobian_evaluations": r.metadata.get("jacobian_evaluations"),
                "rms_err_over_peak_x_a": err, "max_diff_from_default_over_peak": diff}, r

    model = build_exudyn_model(mesh, hw, n_modes=n_modes)
    for label, settings in solver_variants().items():
        ref = simulate(model, cmd, t_end, h_ref, solver_settings=settings)
        row, r = measure(model, label, settings, ref)
        if base is None:
            base = _stroke(r, a0)
        rows.append(row)
        print(json.dumps(row), flush=True)
    for m in sweep_modes:
        mm = build_exudyn_model(mesh, hw, n_modes=m)
        ref = simulate(mm, cmd, t_end, h_ref)
        row, _ = measure(mm, f"{m} fixed-interface modes (default settings)", {}, ref)
        rows.append(row)
        print(json.dumps(row), flush=True)
    return {"case": name, "t_end": t_end, "h": h, "h_ref": h_ref, "n_modes": n_modes,
            "load_average_1min": __import__("os").getloadavg()[0], "rows": rows}


def sweep_table(sw: dict) -> str:
    rows = [f"{sw['case']}, h = {sw['h']:g} s, t_end = {sw['t_end']:g} s, error = RMS(x_a - x_a[h_ref = {sw['h_ref']:g} s]) "
            f"/ peak; 1-min load {sw['load_average_1min']:.1f}",
            "| variant | CB coordinates | wall s | CPU s | sim-s/wall-s | Newton | Jacobians | err x_a | max diff from default |",
            "|---|---|---|---|---|---|---|---|---|"]
    for r in sw["rows"]:
        rows.append(f"| {r['variant']} | {r['cb_coordinates']} | {r['wall_s']:.2f} | {r['cpu_s']:.2f} | "
                    f"{r['sim_s_per_wall_s']:.4f} | {r['newton_iterations']} | {r['jacobian_evaluations']} | "
                    f"{r['rms_err_over_peak_x_a']:.2e} | {r['max_diff_from_default_over_peak']:.1e} |")
    return "\n".join(rows)


def table(results) -> str:
    rows = ["| case | body | FE nodes | CB modes | build s | h s | wall s | CPU s | sim-s/wall-s | sim-s/CPU-s | ms/step "
            "| Newton | Jacobians | err x_a |",
            "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for c in results:
        for r in c["runs"]:
            rows.append(f"| {c['case']} | {c['body']} | {c['fe_nodes']} | {c['cb_modes']} | {c['build_s']:.1f} | "
                        f"{r['h']:.3g} | {r['wall_s']:.2f} | {r['cpu_s']:.2f} | {r['sim_s_per_wall_s']:.3f} | "
                        f"{r['sim_s_per_cpu_s']:.3f} | {r['ms_per_step']:.2f} | {r['newton_iterations']} | "
                        f"{r['jacobian_evaluations']} | {100 * r['rms_err_over_peak_x_a']:.3f} % |")
    return "\n".join(rows)


def body_comparison(results) -> list:
    """Per case and step: the linear body's stroke against the FFRF body's (largest difference over
    the FFRF peak) and the speed ratio."""
    lines = []
    by = {(c["case"], c["body"]): c for c in results}
    for (case, body), c in by.items():
        f = by.get((case, "ffrf"))
        if body != "linear" or f is None:
            continue
        rf = np.asarray(f["ref_x_a"])
        d = np.abs(np.asarray(c["ref_x_a"]) - rf).max() / np.abs(rf).max()
        lines.append(f"{case} h_ref = {c['h_ref']:g} s: linear vs FFRF stroke, largest difference {d:.2e} of peak")
        for rl, rff in zip(c["runs"], f["runs"]):
            d = np.abs(np.asarray(rl["x_a"]) - np.asarray(rff["x_a"])).max() / np.abs(np.asarray(rff["x_a"])).max()
            lines.append(f"{case} h = {rl['h']:.3g} s: linear / FFRF speed {rl['sim_s_per_wall_s'] / rff['sim_s_per_wall_s']:.2f}x "
                         f"wall, {rl['sim_s_per_cpu_s'] / rff['sim_s_per_cpu_s']:.2f}x CPU; stroke difference "
                         f"{d:.2e} of peak")
    return lines


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--t-end", type=float, default=0.3)
    ap.add_argument("--n-modes", type=int, default=20)
    ap.add_argument("--cases", nargs="+", default=["single-engine", "core-stage-ambient"])
    ap.add_argument("--out", default=None)
    ap.add_argument("--solver-sweep", action="store_true", help="compare Exudyn's solver settings (core stage)")
    ap.add_argument("--sweep-modes", nargs="*", type=int, default=[10, 40])
    ap.add_argument("--steps", nargs="+", type=float, default=None,
                    help="step sizes, s (default 1e-3, suggest_step, 1e-4; 0 means suggest_step)")
    ap.add_argument("--bodies", nargs="+", default=["ffrf", "linear"], choices=["ffrf", "linear"],
                    help="structure bodies to time (multibody.linear_body)")
    ap.add_argument("--profile", action="store_true",
                    help="cProfile one simulation (the last case and body) instead: C++ solver vs Python user functions")
    args = ap.parse_args(argv)
    if args.solver_sweep:
        sw = solver_sweep(args.t_end, args.n_modes, args.sweep_modes)
        print(sweep_table(sw))
        if args.out:
            atomic_write_text(args.out, json.dumps(sw, indent=2))
        return
    if args.profile:
        p = profile_case(args.cases[-1], args.t_end, args.n_modes, body=args.bodies[-1])
        print(f"cProfile of {p['case']} ({p['body']} body), {p['t_end']:g} s at h = {p['h']:g} s: {p['profiled_s']:.2f} s "
              f"profiled; 1-min load {os.getloadavg()[0]:.1f}")
        print("| function | calls | own s | cumulative s | cumulative share |\n|---|---|---|---|---|")
        for k, v in sorted(p["functions"].items(), key=lambda kv: -kv[1]["cumulative_s"]):
            print(f"| {k} | {v['calls']} | {v['own_s']:.3f} | {v['cumulative_s']:.3f} | "
                  f"{100 * v['cumulative_s'] / p['profiled_s']:.0f} % |")
        if args.out:
            atomic_write_text(args.out, json.dumps(p, indent=2))
        return
    steps = (1e-3, None, 1e-4) if args.steps is None else tuple(h or None for h in args.steps)
    results = [run_case(c, args.t_end, args.n_modes, steps=steps, body=b) for c in args.cases for b in args.bodies]
    print(f"t_end = {args.t_end} s, error = RMS(x_a - x_a[h_ref]) / peak (same body), h_ref = {results[0]['h_ref']} s; "
          f"1-min load {os.getloadavg()[0]:.1f}")
    print(table(results))
    for c in results:
        for r in c["runs"]:
            if c["case"].startswith("core-stage") and abs(r["h"] - 1e-4) < 1e-12:
                print(f"{c['case']} ({c['body']} body) at h = 1e-4 s: {r['sim_s_per_wall_s']:.3f} sim-s per wall-s, "
                      f"{r['sim_s_per_cpu_s']:.3f} per CPU-s; target {TARGET_RATE:g}, baseline "
                      f"{BASELINE_RATE:g} (before the performance work, idle machine): "
                      f"{r['sim_s_per_wall_s'] / BASELINE_RATE:.2f}x the baseline (wall), stroke error "
                      f"{100 * r['rms_err_over_peak_x_a']:.3f} % of peak (baseline {100 * BASELINE_ERR:.2f} %)")
    for line in body_comparison(results):
        print(line)
    if args.out:
        atomic_write_text(args.out, json.dumps(results, indent=2))


if __name__ == "__main__":
    name = ("multibody-solver-sweep" if "--solver-sweep" in sys.argv else
            "multibody-profile" if "--profile" in sys.argv else "multibody")
    raise SystemExit(results.run(main, name, "Multibody: Exudyn build time, simulated s per wall s, step accuracy"
                                 + {"multibody-solver-sweep": " (Exudyn solver settings)",
                                    "multibody-profile": " (profile)"}.get(name, "")))
