"""Benchmark: a MASV sweep on Dask, samples per second with 1 and 2 local workers against a plain loop.

Issue 13 targets, on the 2-core machine: scaling ratio (2 workers over 1) at least 1.7, and the
sweep's overhead over a plain loop in one process under 10 % at 2,000 samples.

Run: ``PYTHONPATH=. python benchmarks/sweep.py [--case core-stage-ambient] [--quick] [--samples 2000]``.
The structural variant (FEM and modal data) is built once and not timed; the LocalCluster start is
timed separately (it is paid once per sweep, not per sample).  Each sample is the full per-sample
work of ``masv sweep`` (MASV assembly, every actuator's loop-break margins and piston notch,
pendulum and load-resonance modes, closed-loop eigenvalues).  The numbers depend on the load of
the machine: run it on an idle machine for the figures that count.
"""
from __future__ import annotations

import argparse
import os
import time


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
                    help="samples of the plain loop (default: the same; fewer to save time: the rate is per sample)")
    a = ap.parse_args(argv)
    case = load_case(a.case)
    params = [{"name": "actuator.K_ac", "distribution": "uniform", "low": 0.9, "high": 1.1, "relative": True},
              {"name": "load_stiffness_scale", "distribution": "uniform", "low": 0.5, "high": 2.0}]
    params, values = sample_table(spec_from_dict({"sweep": {"samples": a.samples, "seed": 1}, "parameter": params}))
    t0 = time.perf_counter()
    variant = structural_variant(case, case.settings(a.quick))
    print(f"case {a.case} ({'quick' if a.quick else 'default'} settings): {variant.modal.n_modes} modes, "
          f"{variant.modal.n_actuators} actuators; structural variant built once in {time.perf_counter() - t0:.1f} s")
    print(f"machine: {os.cpu_count()} cores, load average {os.getloadavg()[0]:.2f} at start (shared machine: "
          "rerun on an idle one)")
    ns = a.serial_samples or a.samples
    ser = run_serial(variant, params, values[:ns])
    r_ser = ns / ser.wall_s
    print(f"plain loop       : {ns:5d} samples in {ser.wall_s:8.2f} s  {r_ser:8.3f} samples/s")
    rates = {}
    for k in (1, 2):
        t0 = time.perf_counter()
        with dask_client(None, k) as client:
            t_start = time.perf_counter() - t0
            run = run_dask(variant, params, values, client=client)
        rates[k] = a.samples / run.wall_s
        bad = sum(1 for r in run.rows if r["error"])
        print(f"Dask {k} worker(s): {a.samples:5d} samples in {run.wall_s:8.2f} s  {rates[k]:8.3f} samples/s "
              f"(cluster start {t_start:.1f} s, not included; {bad} failed samples)")
    scaling = rates[2] / rates[1]
    overhead = r_ser / rates[1] - 1
    print(f"scaling 2 workers / 1 worker: {scaling:.2f} (target >= 1.7)")
    print(f"time per sample, Dask 1 worker over the plain loop: {1 / rates[1]:.4f} s vs {1 / r_ser:.4f} s, "
          f"overhead {overhead:+.1%} (target < 10 % at 2,000 samples; measured at {a.samples})")
    print(f"load average at the end {os.getloadavg()[0]:.2f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
