"""Benchmark: a MASV sweep on Dask, samples per second with 1 and 2 local workers against a plain loop.

Targets, on a 2-core machine: scaling ratio (2 workers over 1) at least 1.7, and the
sweep's overhead over a plain loop in one process under 10 % at 2,000 samples.

Run: ``PYTHONPATH=. python benchmarks/sweep.py [--case core-stage-ambient] [--quick] [--samples 2000]``.
The structural variant (FEM and modal data) is built once and not timed; the LocalCluster start is
timed separately (it is paid once per sweep, not per sample).  Each sample is the full per-sample
work of ``masv sweep`` (MASV assembly, every actuator's loop-break margins and piston notch,
pendulum and load-resonance modes, closed-loop eigenvalues).

Every process runs one BLAS thread (set below before numpy loads, as Dask's nanny sets it for its
workers), so the plain loop and a worker do the same work.  Figures printed, per configuration:
wall time, samples/s, and the CPU seconds per sample summed over the processes that evaluated the
samples.  On a loaded machine the wall-clock ratios measure the other users as much as the sweep;
the CPU time per sample per worker does not (a worker that gets half a core takes twice the wall
time for the same CPU time), so it is printed beside the machine's load: the Dask overhead in CPU
terms is ``cpu/sample (Dask) / cpu/sample (loop) - 1``.  Extrapolation to 2,000 samples (when a
smaller count is measured on the slow core-stage case) uses only the per-sample figures and the
fixed costs measured here: ``t(N) = t_fixed + N t_sample``.
"""
from __future__ import annotations

import os

for _v in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_v, "1")

import argparse

import numpy as np  # noqa: E402
import time  # noqa: E402


def _load() -> str:
    return "load %.2f %.2f %.2f (1, 5, 15 min)" % os.getloadavg()


def main(argv=None) -> int:
    from verification.cases import load_case
    from verification.sweep.engine import dask_client, run_dask, run_serial
    from verification.sweep.sampling import sample_table
    from verification.sweep.spec import spec_from_dict
    from verification.sweep.variant import structural_variant

    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--case", default="core-stage-ambient")
    ap.add_argument("--quick", action="store_true", help="the case's quick settings (coarser FEM, fewer modes)")
    ap.add_argument("--samples", type=int, default=2000)
    ap.add_argument("--serial-samples", type=int, default=None,
                    help="samples of the plain loop (default: the same samples as Dask, the only fair comparison: "
                         "the cost per sample depends on the sample, the first 400 of the 2,000 core-stage samples "
                         "cost 7.5 %% less than the rest; fewer, taken evenly over the table, to save time)")
    ap.add_argument("--target-samples", type=int, default=2000,
                    help="sample count the overhead target is stated at (extrapolated if --samples is smaller)")
    a = ap.parse_args(argv)
    case = load_case(a.case)
    params = [{"name": "actuator.K_ac", "distribution": "uniform", "low": 0.9, "high": 1.1, "relative": True},
              {"name": "load_stiffness_scale", "distribution": "uniform", "low": 0.5, "high": 2.0}]
    params, values = sample_table(spec_from_dict({"sweep": {"samples": a.samples, "seed": 1}, "parameter": params}))
    t0 = time.perf_counter()
    variant = structural_variant(case, case.settings(a.quick))
    print(f"case {a.case} ({'quick' if a.quick else 'default'} settings): {variant.modal.n_modes} modes, "
          f"{variant.modal.n_actuators} actuators; structural variant built once in {time.perf_counter() - t0:.1f} s")
    print(f"machine: {os.cpu_count()} cores; {_load()} at start (1, 5, 15 min; shared machine)")
    ns = a.serial_samples or a.samples
    # a subset evenly over the table, not its head (measured idle, core stage --quick: the first 400
    # of 2,000 samples 0.2477 s CPU each, the other 1,600 0.2677 s)
    sub = values if ns >= len(values) else values[np.linspace(0, len(values) - 1, ns).round().astype(int)]
    if ns < len(values):
        print(f"plain loop on {ns} of the {len(values)} samples (evenly spaced in the table): the overhead below "
              "compares different samples; use the default (the same samples) for the target")
    ser = run_serial(variant, params, sub)
    r_ser, c_ser = ns / ser.wall_s, ser.cpu_s / ns
    print(f"plain loop       : {ns:5d} samples in {ser.wall_s:8.2f} s  {r_ser:8.3f} samples/s  "
          f"cpu {c_ser:.4f} s/sample, {ser.task_cpu_s / ns:.4f} in the thread  ({_load()})")
    runs, main_cpu = {}, {}
    for k in (1, 2):
        t0 = time.perf_counter()
        with dask_client(None, k) as client:
            t_start = time.perf_counter() - t0
            t1 = time.perf_counter()
            client.scatter(variant, broadcast=True, hash=False)       # the per-sweep fixed cost alone
            t_scatter = time.perf_counter() - t1
            c0 = time.process_time()
            run = run_dask(variant, params, values, client=client)
            main_cpu[k] = time.process_time() - c0                    # client + LocalCluster scheduler
        runs[k] = run
        bad = sum(1 for r in run.rows if r["error"])
        print(f"Dask {k} worker(s): {a.samples:5d} samples in {run.wall_s:8.2f} s  {a.samples / run.wall_s:8.3f} samples/s  "
              f"cpu {run.cpu_s / a.samples:.4f} s/sample in the workers ({run.task_cpu_s / a.samples:.4f} in the task "
              f"threads) + {main_cpu[k] / a.samples:.4f} in the client and scheduler; {run.n_tasks} tasks; cluster "
              f"start {t_start:.1f} s and scatter {t_scatter:.3f} s not in the rate; {bad} failed samples; {_load()}")
    r1, r2 = a.samples / runs[1].wall_s, a.samples / runs[2].wall_s
    c1 = (runs[1].cpu_s + main_cpu[1]) / a.samples
    c2 = (runs[2].cpu_s + main_cpu[2]) / a.samples
    print(f"scaling 2 workers / 1 worker, wall: {r2 / r1:.2f} (target >= 1.7; meaningful only on an idle machine)")
    print(f"scaling from CPU time (2 x cpu/sample with 1 worker over cpu/sample with 2, client and scheduler "
          f"included): {2 * c1 / c2:.2f} (what 2 workers with a core each would give)")
    print(f"time per sample, Dask 1 worker over the plain loop: {1 / r1:.4f} s vs {1 / r_ser:.4f} s wall, "
          f"{c1:.4f} s vs {c_ser:.4f} s CPU: overhead {r_ser / r1 - 1:+.1%} wall, {c1 / c_ser - 1:+.1%} CPU "
          f"(target < 10 %; measured at {a.samples} samples)")
    if a.samples != a.target_samples:
        # the task count does not grow with the samples (batch_bounds): the client/scheduler CPU
        # is taken as fixed, the workers' CPU as per sample
        n = a.target_samples
        t_n = main_cpu[1] + n * runs[1].cpu_s / a.samples
        print(f"extrapolated to {n} samples (workers' CPU per sample, client/scheduler CPU fixed): Dask 1 worker "
              f"{t_n:.0f} s vs loop {n * c_ser:.0f} s CPU, overhead {t_n / (n * c_ser) - 1:+.1%}")
    print(f"{_load()} at the end")
    return 0


if __name__ == "__main__":
    import sys

    import results

    raise SystemExit(results.run(main, "sweep", "Sweep on Dask: samples per second, overhead against a plain loop, scaling"))
