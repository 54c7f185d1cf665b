"""Green Run programme: apparent notch against command amplitude, per nonlinear option.

For one case (default single-engine, --quick settings), the V12 programme
(:mod:`verification.suite.nonlinear`: a stepped sine of 9 dwells over ±20 % of the linear notch per
amplitude, 10 cycles each, 100 steps per period of the highest dwell frequency) with each option alone (off, friction, deadband, bearing, cubic
spring) and the amplitudes 5e-5, 2e-4, 8e-4 A.  Prints, per row: identified (Exudyn) notch, MASV
describing-function notch, their relative difference against ``tolerances.V12_REL``, the notch
amplitudes and the wall time for the simulated time (the baseline for cost: the option "off"),
then writes the notch-against-amplitude figure.  The whole programme on the core stage, ambient
against hot fire term by term, is ``masv greenrun`` (:mod:`verification.greenrun`).

Usage: python benchmarks/greenrun.py [--case single-engine] [--options off friction ...] [--png out.png]
       python benchmarks/greenrun.py --report benchmarks/data/greenrun-core-stage-quick.json --out DIR

``--report`` writes the ``masv greenrun`` report (term-by-term table, the shift's parts, the
explanation in words, the figure) of stored rows without simulating: the core-stage rows measured
for the user guide (``benchmarks/data/greenrun-core-stage-quick.json``, its ``about`` says how).
"""
from __future__ import annotations

import argparse
import dataclasses
import json
import sys
import time

sys.exudynFast = True
import results  # noqa: E402  (benchmarks/results.py, before this directory leaves sys.path)
# benchmarks/multibody.py is named like the package: drop this directory so `import multibody` finds the package
from pathlib import Path  # noqa: E402
sys.path = [p for p in sys.path if Path(p or ".").resolve() != Path(__file__).resolve().parent]

from fem_models.hardware.nonlinear import BearingElasticity, Deadband, GimbalFriction, LoadSpring, Nonlinear  # noqa: E402
from verification import formulations as F  # noqa: E402
from verification import tolerances as tol  # noqa: E402
from verification.cases import load_case  # noqa: E402
from verification.suite import nonlinear as V  # noqa: E402

OPTIONS = {
    "off": Nonlinear(),
    "friction": Nonlinear(friction=GimbalFriction(coulomb_torque=1.0e3, velocity_scale=1.0e-3)),
    "deadband": Nonlinear(deadband=Deadband(half_width=5.0e-5)),
    "bearing": Nonlinear(bearing=BearingElasticity(stiffness=5.0e7, block_mass=20.0, block_inertia=1.0)),
    "cubic": Nonlinear(load_spring=LoadSpring(cubic=1.0e14)),
}


def main(argv=None) -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--case", default="single-engine")
    ap.add_argument("--options", nargs="+", default=list(OPTIONS), choices=list(OPTIONS))
    ap.add_argument("--png", default="greenrun_notch.png")
    ap.add_argument("--report", help="stored green-run rows (JSON with 'results' and 'dwell'): write their report")
    ap.add_argument("--out", default="greenrun-report", help="report directory for --report")
    a = ap.parse_args(argv)
    if a.report:
        report(a.report, a.out)
        return
    case = load_case(a.case)
    t0 = time.perf_counter()
    f = F.build(case, case.settings(True), exudyn=False, kinematics=False)
    print(f"build (mesh, modes, MASV): {time.perf_counter() - t0:.1f} s")
    series = {}
    for name in a.options:
        rows = V.run(f, dataclasses.replace(f.hardware, nonlinear=OPTIONS[name]))
        series[name] = rows
        for r in rows:
            err = abs(r["masv_df_notch_hz"] - r["exudyn_notch_hz"]) / r["exudyn_notch_hz"]
            sim_s = r["sim_s"]
            print(f"{name:9s} {r['amplitude_A']:8.1e} A  Exudyn {r['exudyn_notch_hz']:7.4f} Hz  MASV-DF "
                  f"{r['masv_df_notch_hz']:7.4f} Hz  err {err:.4f} (tol {tol.V12_REL})  theta {r['theta_rad']:.3g} rad  "
                  f"d {r['deflection_m']:.3g} m  {r['wall_s']:.0f} s wall for {sim_s:g} sim s  {'; '.join(r['outside'])}",
                  flush=True)
    V.notch_figure(series).savefig(a.png, dpi=110)
    print(json.dumps({k: [{kk: vv for kk, vv in r.items()} for r in v] for k, v in series.items()}, default=str))
    print(f"figure: {a.png}")


def report(path: str, out: str) -> None:
    """The ``masv greenrun`` report of stored rows (module docstring); prints its summary tables."""
    from verification import greenrun as G
    from verification.greenrun_command import report_results
    from verification.report import write_report

    data = json.loads(Path(path).read_text())
    res = data["results"]
    names = list(res)
    amps = sorted({r["amplitude_A"] for c in res.values() for t, rows in c.items() if t not in G.LINEAR_TERMS
                   for r in rows})
    reps = report_results(res, names, "E1-pitch", amps, data["dwell"], str(G.DEFAULT_NONLINEAR),
                          accuracy_hz=G.identification_accuracy_hz(res))
    where = write_report(reps, out, command=f"python benchmarks/greenrun.py --report {path}",
                         settings={"quick": True, "cases": names}, force=True)
    for name, t in reps[-1].tables.items():
        print(name)
        print("  " + " | ".join(t["columns"]))
        for row in t["rows"]:
            print("  " + " | ".join(f"{v:+.4f}" if isinstance(v, float) else str(v) for v in row))
    for f in reps[-1].findings:
        print("-", f.text)
    print(f"report: {where / 'report.html'}")


if __name__ == "__main__":
    # --report re-renders stored rows: it measures nothing, so it records nothing
    raise SystemExit(results.run(main, None if "--report" in sys.argv else "greenrun",
                                 "Green Run programme: V12 notch against amplitude per nonlinear option"))
