"""Run a sweep on Dask: one task per batch of samples, the shared variant sent once.

By default a ``distributed.LocalCluster`` on this machine (worker processes, one thread each);
with ``scheduler="tcp://host:8786"`` the same sweep runs on a user's cluster through
``distributed.Client(address)`` (the workers need this package importable).  The structural
variant (modal data: numpy arrays) is scattered to every worker once (``broadcast=True``); each
task evaluates a batch of samples (a few tasks per worker thread, :func:`batch_bounds`) and
returns their outputs as one float array.  Dask reschedules the tasks of a worker
that dies (``distributed.scheduler.allowed-failures``), and each sample's result depends only on
its values, so a lost worker changes neither the rows nor their order.

Every row holds the sample's index, its inputs and its outputs (:data:`OUTPUT_UNITS`); a sample
whose model cannot be built or analysed keeps its inputs with an ``error`` text and NaN outputs.
"""
from __future__ import annotations

import contextlib
import math
import time
from dataclasses import dataclass

import numpy as np

from masv.metrics import model_metrics

from .variant import Variant, sample_model

#: Output columns per actuator (name pattern, unit) and per model.
ACTUATOR_OUTPUTS = (("gain_margin[{a}]", "dB"), ("phase_crossover[{a}]", "Hz"), ("phase_margin[{a}]", "deg"),
                    ("gain_crossover[{a}]", "Hz"), ("notch[{a}]", "Hz"))
SUMMARY_OUTPUTS = (("least_phase_margin", "deg"), ("least_gain_margin", "dB"), ("lowest_load_resonance", "Hz"),
                   ("least_damping_ratio", "1"), ("least_damped_frequency", "Hz"), ("max_real_part", "1/s"),
                   ("stable", "bool"))


def col(name: str, unit: str) -> str:
    return f"{name} [{unit}]"


def output_columns(actuator_names, n_rigid: int) -> list[str]:
    cols = [col(n.format(a=a), u) for a in actuator_names for n, u in ACTUATOR_OUTPUTS]
    cols += [col(f"pendulum_{k + 1}", "Hz") for k in range(n_rigid)]
    cols += [col(f"load_resonance_{k + 1}", "Hz") for k in range(n_rigid)]
    return cols + [col(n, u) for n, u in SUMMARY_OUTPUTS]


def evaluate_sample(variant: Variant, params, values) -> dict:
    """The output row of one sample (column -> value)."""
    m = model_metrics(sample_model(variant, params, values))
    row = {}
    for a, am in m.actuators.items():
        for (n, u), v in zip(ACTUATOR_OUTPUTS, (am.gain_margin_db, am.phase_crossover_hz, am.phase_margin_deg,
                                                 am.gain_crossover_hz, am.notch_hz)):
            row[col(n.format(a=a), u)] = float(v)
    for k, x in enumerate(m.pendulum_hz):
        row[col(f"pendulum_{k + 1}", "Hz")] = x
    for k, x in enumerate(m.load_resonance_hz):
        row[col(f"load_resonance_{k + 1}", "Hz")] = x
    for (n, u), v in zip(SUMMARY_OUTPUTS, (m.least_phase_margin_deg, m.least_gain_margin_db, min(m.load_resonance_hz),
                                           m.least_damping_ratio, m.least_damped_hz, m.max_real_part, m.stable)):
        row[col(n, u)] = v
    return row


def evaluate_batch(batch, variant: Variant, params, out_cols=None) -> tuple:
    """``(indices, outputs, errors, (cpu_s, thread_cpu_s))`` of a batch ``(indices, values)`` (runs on a worker).

    ``outputs`` is an (n, len(out_cols)) float array in ``out_cols`` order (NaN for a sample that
    cannot be built or analysed, whose error text is in ``errors``): one array per batch goes back
    to the client, not one dict of column names per sample.  ``cpu_s`` is the CPU time of the whole
    process while the batch ran (with a Dask worker's own threads), ``thread_cpu_s`` that of the
    thread that evaluated it: the benchmark's per-sample costs, meaningful on a loaded machine."""
    t0, t0_thread = time.process_time(), time.thread_time()
    idx, vals = batch
    cols = out_cols or output_columns(variant.actuators, variant.modal.n_gimbal_modes)
    out = np.full((len(idx), len(cols)), math.nan)
    errors = [""] * len(idx)
    for k, values in enumerate(vals):
        try:
            row = evaluate_sample(variant, params, values)
            out[k] = [row[c] for c in cols]
        except Exception as exc:        # a sample that cannot be built is a row with its error
            errors[k] = f"{type(exc).__name__}: {exc}"
    return np.asarray(idx), out, errors, (time.process_time() - t0, time.thread_time() - t0_thread)


@dataclass(frozen=True)
class SweepRun:
    """What a sweep produced: the rows (in sample order), the column order and the timings.

    ``cpu_s``: CPU seconds of the processes that evaluated the samples while they ran (summed over
    the workers, their Dask threads included); ``task_cpu_s``: of the evaluating threads only;
    ``n_tasks``: how many Dask tasks (batches) carried them."""

    rows: list              # dicts, one per sample
    input_columns: list
    output_columns: list
    wall_s: float
    n_workers: int
    scheduler: str
    cpu_s: float = math.nan
    n_tasks: int = 1
    task_cpu_s: float = math.nan

    def column(self, name) -> np.ndarray:
        return np.array([r.get(name, math.nan) for r in self.rows], dtype=float)


def _rows(results, params, values, out_cols) -> list:
    """Rows in sample order from the batches' ``(indices, outputs, errors, cpu)``."""
    n = len(values)
    outs = np.full((n, len(out_cols)), math.nan)
    errs = [""] * n
    for idx, out, err, _ in results:
        outs[idx] = out
        for i, e in zip(idx, err):
            errs[int(i)] = e
    stable = col("stable", "bool")
    rows = []
    for i in range(n):
        d = {"sample": i}
        d.update({p.column: float(v) for p, v in zip(params, values[i])})
        d.update({c: float(x) for c, x in zip(out_cols, outs[i])})
        if not errs[i]:
            d[stable] = bool(d[stable])
        d["error"] = errs[i]
        rows.append(d)
    return rows


#: Default batching: about this many tasks per worker thread (so that the last round leaves
#: little idle time and a lost worker costs one batch), and at least this many tasks in all so
#: that the progress bar moves in steps of a few per cent.
TASKS_PER_THREAD = 4
MIN_TASKS = 24


def batch_bounds(n: int, threads: int, batch_size: int | None = None) -> list:
    """``[(start, stop)]`` of the batches of ``n`` samples: ``batch_size`` each, or by default
    ``max(TASKS_PER_THREAD threads, MIN_TASKS)`` tasks rounded up to a multiple of ``threads``,
    of equal size within one sample (``numpy.array_split``)."""
    if n == 0:
        return []
    if batch_size:
        return [(k, min(k + batch_size, n)) for k in range(0, n, batch_size)]
    threads = max(threads, 1)
    tasks = math.ceil(max(TASKS_PER_THREAD * threads, MIN_TASKS) / threads) * threads
    edges = np.linspace(0, n, min(tasks, n) + 1).round().astype(int)
    return [(int(a), int(b)) for a, b in zip(edges[:-1], edges[1:]) if b > a]


def run_serial(variant: Variant, params, values: np.ndarray) -> SweepRun:
    """The same sweep as a plain loop in this process (the benchmark's reference, no Dask)."""
    out_cols = output_columns(variant.actuators, variant.modal.n_gimbal_modes)
    t0 = time.perf_counter()
    res = evaluate_batch((np.arange(len(values)), np.asarray(values)), variant, tuple(params), out_cols)
    wall = time.perf_counter() - t0
    return SweepRun(_rows([res], params, values, out_cols), [p.column for p in params], out_cols,
                    wall, 1, "serial loop", res[3][0], 1, res[3][1])


def run_dask(variant: Variant, params, values: np.ndarray, *, client=None, scheduler: str | None = None,
             workers: int = 2, batch_size: int | None = None, progress=None, checkpoint=None) -> SweepRun:
    """Evaluate every sample on Dask.

    The variant is scattered to every worker once (``broadcast=True``) and each task gets its
    batch's sample values only (a few floats per sample); each task returns one float array.

    Parameters
    ----------
    client : distributed.Client, optional
        Use this client (its cluster is left running).
    scheduler : str, optional
        Address of a running scheduler (``tcp://host:8786``); else a LocalCluster of ``workers``
        processes with one thread each, closed at the end.
    batch_size : int, optional
        Samples per task (default: :func:`batch_bounds`, a few tasks per worker thread).  The rows
        do not depend on it, nor on the number of workers.
    progress : callable(done, total), optional
        Called as batches complete (``distributed.as_completed``).
    checkpoint : verification.sweep.checkpoint.Checkpoint, optional
        Samples it holds are taken from it, not evaluated again; each batch that completes is
        added to it.
    """
    from distributed import as_completed

    if client is None:
        with dask_client(scheduler, workers) as c:
            return run_dask(variant, params, values, client=c, batch_size=batch_size, progress=progress,
                            checkpoint=checkpoint)
    info = client.scheduler_info()["workers"]
    n_w = max(len(info), 1)
    threads = sum(w.get("nthreads", 1) for w in info.values()) or 1
    values = np.asarray(values, float)
    n = len(values)
    out_cols = output_columns(variant.actuators, variant.modal.n_gimbal_modes)
    t0 = time.perf_counter()
    results = checkpoint.load(n, len(out_cols)) if checkpoint is not None else []
    kept = np.zeros(n, dtype=bool)
    for part in results:
        kept[part[0]] = True
    todo = np.flatnonzero(~kept)
    done = n - todo.size
    if progress and done:
        progress(done, n)
    work = [(todo[a:b], values[todo[a:b]]) for a, b in batch_bounds(todo.size, threads, batch_size)]
    futures = []
    if work:
        shared = client.scatter(variant, broadcast=True, hash=False)
        futures = client.map(evaluate_batch, work, variant=shared, params=tuple(params), out_cols=out_cols,
                             pure=False)
    for fut in as_completed(futures):
        part = fut.result()
        if checkpoint is not None:
            checkpoint.add(part)
        results.append(part)
        done += len(part[0])
        if progress:
            progress(done, n)
    wall = time.perf_counter() - t0
    out_cols = output_columns(variant.actuators, variant.modal.n_gimbal_modes)
    addr = client.scheduler.address
    return SweepRun(_rows(results, params, values, out_cols), [p.column for p in params], out_cols, wall, n_w, addr,
                    float(sum(r[3][0] for r in results)), len(work), float(sum(r[3][1] for r in results)))


#: Dask settings of a LocalCluster (its scheduler runs in this process, its workers in theirs): no
#: statistical profiler (it samples every thread's stack every 10 ms in the worker process, CPU
#: taken from the samples; a sweep has no use for it), and the event-loop tick (20 ms), memory
#: monitor (100 ms) and system monitor (500 ms) slowed down: measured on rs25-simplex (1 worker,
#: 300 samples) they took 2.2 % of the task CPU in the worker and 4.7 % in the scheduler/client
#: process with the defaults, 1.0 % and 2.6 % with these.  The nanny's environment keeps Dask's
#: one-thread BLAS settings but not its ``MALLOC_TRIM_THRESHOLD_=65536``: setting that variable
#: turns off glibc's dynamic mmap threshold, so every large temporary array is mmap'ed and
#: page-faulted afresh; measured on core-stage-ambient --quick (48 samples, idle machine) the
#: worker's CPU per sample was 0.278 s with it and 0.215 s without, against 0.197 s in a plain
#: loop (overhead +41 % -> +12 % CPU).
LOCAL_WORKER_CONFIG = {"distributed.worker.profile.enabled": False,
                       "distributed.admin.tick.interval": "500ms",
                       "distributed.worker.memory.monitor-interval": "1s",
                       "distributed.admin.system-monitor.interval": "2s",
                       "distributed.nanny.pre-spawn-environ": {"OMP_NUM_THREADS": 1, "MKL_NUM_THREADS": 1,
                                                               "OPENBLAS_NUM_THREADS": 1}}


def warm_up(client) -> None:
    """Import the sweep's modules on every worker now (the first task would otherwise pay the
    import of numpy, scipy, python-control and MASV: seconds on a loaded machine)."""
    import importlib

    client.run(importlib.import_module, "verification.sweep.engine")


#: Seconds a client waits for a running scheduler (Dask's default is 30 s).
CONNECT_TIMEOUT_S = 10


@contextlib.contextmanager
def dask_client(scheduler: str | None = None, workers: int = 2):
    """A ``distributed.Client``: to the running scheduler at ``scheduler``, or to a new
    LocalCluster of ``workers`` processes with one thread each (closed on exit), its workers
    configured by :data:`LOCAL_WORKER_CONFIG` and warmed up (:func:`warm_up`)."""
    import dask
    from distributed import Client, LocalCluster

    if scheduler:                   # checked to answer before the run (commands_common.check_scheduler)
        with Client(scheduler, timeout=f"{CONNECT_TIMEOUT_S}s") as c:
            yield c
        return
    with dask.config.set(LOCAL_WORKER_CONFIG), \
            LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=None) as cl, \
            Client(cl) as c:
        warm_up(c)
        yield c
