"""Benchmark of ``masv verify``: wall and CPU time per step, share of the run, against the targets.

Runs :func:`verification.runner.run_case` on each case (default and/or ``--quick`` settings) and
prints, per step of the runner ("FEM mesh", "V4 residual vs all modes", ...), the wall time, the
CPU time of the main process (all its threads: on a machine loaded by other jobs the CPU time is the
steadier figure), the share of the run's wall time, and the step's figure of the baseline profile
(``BASELINE``: the runner before the performance work, core-stage-ambient default, idle 2-core machine, the figures
of ``verification.runner.FEM_STEPS`` as first measured).  The totals are compared with the targets
of the performance work: default under 30 s, ``--quick`` under 15 s, and with the baseline totals (80 s
default, 60 s quick, idle), as ratios.  The worker processes of ``verification.workers`` (V3's beam
and V4 from the start, V9's simulation) are timed as a whole: their CPU seconds are printed beside
the main process's, and the step that waits for a worker shows only the wait.

``--cprofile N`` also prints the N functions with the largest cumulative time (cProfile).

Usage: python benchmarks/verify.py [--cases core-stage-ambient] [--modes default quick]
                                   [--cprofile 25] [--out file.json]
"""
from __future__ import annotations

import argparse
import cProfile
import io
import json
import os
import pstats
import sys
import time
from contextlib import contextmanager
from pathlib import Path

import results  # noqa: E402  (benchmarks/results.py, before this directory leaves sys.path)
# benchmarks/multibody.py is named like the package: drop this directory so `import multibody` finds it
sys.path = [p for p in sys.path if Path(p or ".").resolve() != Path(__file__).resolve().parent]

#: Per-step wall seconds before the performance work (core-stage-ambient default, idle machine): the runner's
#: first profile (``verification.runner.FEM_STEPS``), kept here because the runner's table is an
#: estimate of the time left and may be updated.
BASELINE = {"FEM mesh": 7.4, "FEM modes + exact residual": 3.8, "MASV": 0.1, "Exudyn model": 8.1,
            "Exudyn linearisation": 4.7, "V3 FEM vs analytic": 1.4, "V4 residual vs all modes": 18.7,
            "V5 geometry": 3.0, "V6 spring eigenfrequencies": 0.7, "V7 load stiffness": 0.1,
            "V8 closed loop": 13.3, "V9 step response": 19.9, "V10 cutoff convergence": 0.1,
            "V11 baseline": 0.5, "plots": 0.1}
#: Totals before the performance work (idle machine, s) and its targets (s).
BASELINE_TOTAL = {"default": 80.0, "quick": 60.0}
TARGET_TOTAL = {"default": 30.0, "quick": 15.0}


def _timed_steps(cpu: dict):
    """A subclass of the runner's step timer that also records the CPU time of each step."""
    from verification import runner

    class Steps(runner._Steps):
        @contextmanager
        def __call__(self, name):
            c0 = time.process_time()
            with super().__call__(name):
                yield
            cpu[name] = time.process_time() - c0

    return Steps


def _children_cpu() -> float:
    """CPU seconds of this process's finished worker processes (``verification.workers``)."""
    import resource

    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def run(case_name: str, quick: bool, say) -> dict:
    from verification import runner
    from verification.cases import case_path, load_case_file

    case = load_case_file(case_path(case_name))
    cpu: dict = {}
    original = runner._Steps
    runner._Steps = _timed_steps(cpu)
    try:
        k0 = _children_cpu()
        c0, t0 = time.process_time(), time.perf_counter()
        res = runner.run_case(case, quick=quick, progress=say)
        wall, cpu_total = time.perf_counter() - t0, time.process_time() - c0
        cpu_workers = _children_cpu() - k0
    finally:
        runner._Steps = original
    if res.error:
        raise SystemExit(f"{case_name}: the case errored: {res.error}")
    steps = {k: v for k, v in res.timings.items() if k != "total"}
    return {"case": case_name, "mode": "quick" if quick else "default", "wall_s": wall, "cpu_s": cpu_total,
            "cpu_workers_s": cpu_workers,
            "load_average_1min": os.getloadavg()[0], "passed": sum(c.passed for c in res.checks),
            "checks": len(res.checks),
            "steps": [{"step": k, "wall_s": v, "cpu_s": cpu.get(k, float("nan")), "share": v / wall,
                       "baseline_s": BASELINE.get(k)} for k, v in steps.items()]}


def table(r: dict) -> str:
    mode = r["mode"]
    rows = [(f"{r['case']} ({mode}): {r['wall_s']:.1f} s wall, {r['cpu_s']:.1f} s CPU in the main process + "
             f"{r['cpu_workers_s']:.1f} s in worker processes (V3 beam + V4, V9 simulation), {r['passed']}/{r['checks']} "
             f"checks pass, 1-min load {r['load_average_1min']:.1f} on {os.cpu_count()} cores"),
            "| step | wall s | CPU s | share of run | baseline s (idle) | baseline / now (wall) |",
            "|---|---|---|---|---|---|"]
    for s in sorted(r["steps"], key=lambda s: -s["wall_s"]):
        b = s["baseline_s"]
        ratio = f"{b / s['wall_s']:.2f}x" if b and s["wall_s"] > 0 else ""
        rows.append(f"| {s['step']} | {s['wall_s']:.2f} | {s['cpu_s']:.2f} | {100 * s['share']:.1f} % | "
                    f"{'' if b is None else f'{b:.1f}'} | {ratio} |")
    rows.append(f"total: {r['wall_s']:.1f} s wall; target {TARGET_TOTAL[mode]:.0f} s "
                f"({'met' if r['wall_s'] <= TARGET_TOTAL[mode] else 'NOT met'}); baseline {BASELINE_TOTAL[mode]:.0f} s idle, "
                f"{BASELINE_TOTAL[mode] / r['wall_s']:.2f}x faster (wall; main + worker CPU "
                f"{BASELINE_TOTAL[mode] / (r['cpu_s'] + r['cpu_workers_s']):.2f}x)")
    return "\n".join(rows)


def main(argv=None):
    from verification.cli import _fast_exudyn

    _fast_exudyn()                 # the module `masv verify` uses (before the first import of exudyn)
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cases", nargs="+", default=["core-stage-ambient"])
    ap.add_argument("--modes", nargs="+", choices=["default", "quick"], default=["default", "quick"])
    ap.add_argument("--cprofile", type=int, default=0, metavar="N", help="print the N top functions (cumulative)")
    ap.add_argument("--verbose", action="store_true", help="print the runner's progress to stderr")
    ap.add_argument("--out", default=None)
    args = ap.parse_args(argv)
    say = (lambda s: print(s, file=sys.stderr)) if args.verbose else (lambda s: None)
    results = []
    for name in args.cases:
        for mode in args.modes:
            prof = cProfile.Profile() if args.cprofile else None
            if prof:
                prof.enable()
            r = run(name, mode == "quick", say)
            if prof:
                prof.disable()
                buf = io.StringIO()
                pstats.Stats(prof, stream=buf).sort_stats("cumulative").print_stats(args.cprofile)
                r["cprofile"] = buf.getvalue()
            results.append(r)
            print(table(r))
            if prof:
                print(r["cprofile"])
            print()
    if args.out:
        from masv.files import atomic_write_text
        atomic_write_text(args.out, json.dumps(results, indent=2))


if __name__ == "__main__":
    raise SystemExit(results.run(main, "verify", "masv verify: wall and CPU time per step"))
