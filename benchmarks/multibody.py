"""Benchmark of the Exudyn TVC model: build time, simulated seconds per wall second, step accuracy.

For single_engine and core_stage (fem_models configs "single-engine", "core-stage-ambient"): build
(mesh + Craig-Bampton + assembly), then a 0.1 mA small step on the first actuator simulated at
h = 1e-3 s, at ``suggest_step(f_valve)`` (20 steps per period of the fastest mode of interest, the
servovalve, 80 Hz -> 6.25e-4 s) and at 1e-4 s, each compared with h = 2.5e-5 s (RMS of the stroke
difference over its peak).  Prints a table (wall s, simulated s per wall s, ms per step, Newton
iterations and Jacobian evaluations per run, error) and the JSON record.
Uses the fast Exudyn module (``sys.exudynFast = True`` before importing exudyn).

Usage: python benchmarks/multibody.py [--t-end 0.3] [--cases single-engine core-stage-ambient] [--out file.json]
"""
from __future__ import annotations

import argparse
import json
import sys
import time

sys.exudynFast = True
# this file is named like the package: drop its own directory so `import multibody` finds the package
from pathlib import Path  # noqa: E402
sys.path = [p for p in sys.path if Path(p or ".").resolve() != Path(__file__).resolve().parent]

import numpy as np  # noqa: E402

from fem_models.configs import load_config  # noqa: E402
from fem_models.structures import build_structure  # noqa: E402
from masv.files import atomic_write_text  # noqa: E402
from multibody.exudyn_model import build_exudyn_model  # noqa: E402
from multibody.simulate import simulate, suggest_step  # noqa: E402


#: Core-stage simulated seconds per wall second at h = 1e-4 s: target of issue 12 and the figure
#: before it (idle machine), with the stroke error against h = 2.5e-5 s then (fraction of peak).
TARGET_RATE, BASELINE_RATE, BASELINE_ERR = 0.1, 0.025, 2e-4


def run_case(name: str, t_end: float, n_modes: int, steps=(1e-3, None, 1e-4), h_ref=2.5e-5) -> dict:
    """``None`` in ``steps`` is ``suggest_step`` of the fastest servovalve (omega_v / 2 pi)."""
    hw = load_config(name)
    t0 = time.perf_counter()
    mesh = build_structure(hw)
    model = build_exudyn_model(mesh, hw, n_modes=n_modes)
    build = time.perf_counter() - t0
    a0 = hw.actuator_names[0]
    cmd = {a0: lambda t: 1e-4}
    f_valve = max(a.params.omega_v for a in hw.actuators) / (2 * np.pi)
    h_suggest = suggest_step(f_valve)
    ref = simulate(model, cmd, t_end, h_ref)
    out = {"case": name, "fe_nodes": model.metadata["n_fe_nodes"], "cb_modes": model.metadata["n_modes_total"],
           "build_s": build, "t_end": t_end, "h_ref": h_ref, "h_suggest": h_suggest, "f_valve_hz": f_valve,
           "ref_wall_s": ref.wall_time, "runs": []}
    for h in steps:
        h = h_suggest if h is None else h
        r = simulate(model, cmd, t_end, h)
        # compare at common times (interpolate the reference: h need not be a multiple of h_ref)
        xr = np.interp(r.time, ref.time, ref.x_a[a0]) - ref.x_a[a0][0]
        x = r.x_a[a0] - r.x_a[a0][0]
        err = float(np.sqrt(np.mean((x - xr)**2)) / np.abs(xr).max())
        out["runs"].append({"h": h, "wall_s": r.wall_time, "sim_s_per_wall_s": r.realtime_factor,
                            "ms_per_step": 1e3 * r.wall_time / r.metadata["steps"],
                            "newton_iterations": r.metadata.get("newton_iterations"),
                            "jacobian_evaluations": r.metadata.get("jacobian_evaluations"),
                            "rms_err_over_peak_x_a": err})
    return out


def table(results) -> str:
    rows = ["| case | FE nodes | CB modes | build s | h s | wall s | sim-s/wall-s | ms/step | Newton | Jacobians | err x_a |",
            "|---|---|---|---|---|---|---|---|---|---|---|"]
    for c in results:
        for r in c["runs"]:
            rows.append(f"| {c['case']} | {c['fe_nodes']} | {c['cb_modes']} | {c['build_s']:.1f} | {r['h']:.3g} | "
                        f"{r['wall_s']:.2f} | {r['sim_s_per_wall_s']:.3f} | {r['ms_per_step']:.2f} | "
                        f"{r['newton_iterations']} | {r['jacobian_evaluations']} | {100 * r['rms_err_over_peak_x_a']:.3f} % |")
    return "\n".join(rows)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--t-end", type=float, default=0.3)
    ap.add_argument("--n-modes", type=int, default=20)
    ap.add_argument("--cases", nargs="+", default=["single-engine", "core-stage-ambient"])
    ap.add_argument("--out", default=None)
    args = ap.parse_args(argv)
    results = [run_case(c, args.t_end, args.n_modes) for c in args.cases]
    text = json.dumps(results, indent=2)
    print(f"t_end = {args.t_end} s, error = RMS(x_a - x_a[h_ref]) / peak, h_ref = {results[0]['h_ref']} s")
    print(table(results))
    for c in results:
        for r in c["runs"]:
            if c["case"].startswith("core-stage") and abs(r["h"] - 1e-4) < 1e-12:
                print(f"{c['case']} at h = 1e-4 s: {r['sim_s_per_wall_s']:.3f} sim-s per wall-s; target "
                      f"{TARGET_RATE:g} (issue 12), baseline {BASELINE_RATE:g} (main before issue 12, idle machine): "
                      f"{r['sim_s_per_wall_s'] / BASELINE_RATE:.2f}x the baseline, stroke error "
                      f"{100 * r['rms_err_over_peak_x_a']:.3f} % of peak (baseline {100 * BASELINE_ERR:.2f} %); "
                      f"1-min load average {__import__('os').getloadavg()[0]:.1f}")
    print(text)
    if args.out:
        atomic_write_text(args.out, text)


if __name__ == "__main__":
    main()
