"""Benchmark of the Exudyn TVC model: build time, simulated seconds per wall second, step accuracy.

For single_engine and core_stage (fem_models configs "single-engine", "core-stage-ambient"): build
(mesh + Craig-Bampton + assembly), then a 10 mA-scale small step on the first actuator simulated at
h = 1e-3 and 1e-4 s and compared with h = 2.5e-5 s (RMS of the stroke difference over its peak).
Uses the fast Exudyn module (``sys.exudynFast = True`` before importing exudyn).

Usage: python benchmarks/multibody.py [--t-end 0.2] [--cases single-engine core-stage-ambient] [--out file.json]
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
from multibody.simulate import simulate  # noqa: E402


def run_case(name: str, t_end: float, n_modes: int, steps=(1e-3, 1e-4), h_ref=2.5e-5) -> dict:
    hw = load_config(name)
    t0 = time.perf_counter()
    mesh = build_structure(hw)
    model = build_exudyn_model(mesh, hw, n_modes=n_modes)
    build = time.perf_counter() - t0
    a0 = hw.actuator_names[0]
    cmd = {a0: lambda t: 1e-4}
    ref = simulate(model, cmd, t_end, h_ref)
    out = {"case": name, "fe_nodes": model.metadata["n_fe_nodes"], "cb_modes": model.metadata["n_modes_total"],
           "build_s": build, "t_end": t_end, "h_ref": h_ref, "runs": []}
    for h in steps:
        r = simulate(model, cmd, t_end, h)
        k = int(round(h / h_ref))
        xr = ref.x_a[a0][::k][: len(r.time)] - ref.x_a[a0][0]
        x = r.x_a[a0] - r.x_a[a0][0]
        err = float(np.sqrt(np.mean((x - xr)**2)) / np.abs(xr).max())
        out["runs"].append({"h": h, "wall_s": r.wall_time, "sim_s_per_wall_s": r.realtime_factor,
                            "rms_err_over_peak_x_a": err})
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--t-end", type=float, default=0.2)
    ap.add_argument("--n-modes", type=int, default=20)
    ap.add_argument("--cases", nargs="+", default=["single-engine", "core-stage-ambient"])
    ap.add_argument("--out", default=None)
    args = ap.parse_args(argv)
    results = [run_case(c, args.t_end, args.n_modes) for c in args.cases]
    text = json.dumps(results, indent=2)
    print(text)
    if args.out:
        atomic_write_text(args.out, text)


if __name__ == "__main__":
    main()
