"""Run a sweep on Dask: one task per batch of samples, the shared variant sent once.

By default a ``distributed.LocalCluster`` on this machine (worker processes, one thread each);
with ``scheduler="tcp://host:8786"`` the same sweep runs on a user's cluster through
``distributed.Client(address)`` (the workers need this package importable).  The structural
variant (modal data: numpy arrays) is scattered to every worker once (``broadcast=True``); each
task evaluates a batch of samples and returns their rows.  Dask reschedules the tasks of a worker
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


def evaluate_batch(batch, variant: Variant, params) -> list:
    """``[(index, row or None, error text)]`` of a batch ``[(index, values)]`` (runs on a worker)."""
    out = []
    for i, values in batch:
        try:
            out.append((i, evaluate_sample(variant, params, values), ""))
        except Exception as exc:        # a sample that cannot be built is a row with its error
            out.append((i, None, f"{type(exc).__name__}: {exc}"))
    return out


@dataclass(frozen=True)
class SweepRun:
    """What a sweep produced: the rows (in sample order), the column order and the timings."""

    rows: list              # dicts, one per sample
    input_columns: list
    output_columns: list
    wall_s: float
    n_workers: int
    scheduler: str

    def column(self, name) -> np.ndarray:
        return np.array([r.get(name, math.nan) for r in self.rows], dtype=float)


def _rows(results, params, values, out_cols) -> list:
    rows = []
    for i, row, err in sorted(results, key=lambda r: r[0]):
        d = {"sample": int(i)}
        d.update({p.column: float(v) for p, v in zip(params, values[i])})
        d.update(row if row is not None else {c: math.nan for c in out_cols})
        d["error"] = err
        rows.append(d)
    return rows


def batches(n: int, size: int) -> list:
    return [list(range(k, min(k + size, n))) for k in range(0, n, size)]


def run_serial(variant: Variant, params, values: np.ndarray) -> SweepRun:
    """The same sweep as a plain loop in this process (the benchmark's reference, no Dask)."""
    t0 = time.perf_counter()
    res = evaluate_batch(list(enumerate(values)), variant, params)
    out_cols = output_columns(variant.actuators, variant.modal.n_gimbal_modes)
    return SweepRun(_rows(res, params, values, out_cols), [p.column for p in params], out_cols,
                    time.perf_counter() - t0, 1, "serial loop")


def run_dask(variant: Variant, params, values: np.ndarray, *, client=None, scheduler: str | None = None,
             workers: int = 2, batch_size: int | None = None, progress=None) -> SweepRun:
    """Evaluate every sample on Dask.

    Parameters
    ----------
    client : distributed.Client, optional
        Use this client (its cluster is left running).
    scheduler : str, optional
        Address of a running scheduler (``tcp://host:8786``); else a LocalCluster of ``workers``
        processes with one thread each, closed at the end.
    batch_size : int, optional
        Samples per task (default: about 4 tasks per worker, at most 16 samples, so a lost worker
        costs little and the load stays balanced).
    progress : callable(done, total), optional
        Called as batches complete (``distributed.as_completed``).
    """
    from distributed import as_completed

    if client is None:
        with dask_client(scheduler, workers) as c:
            return run_dask(variant, params, values, client=c, batch_size=batch_size, progress=progress)
    n_w = max(len(client.scheduler_info()["workers"]), 1)
    n = len(values)
    size = batch_size or max(1, min(16, math.ceil(n / (4 * n_w))))
    t0 = time.perf_counter()
    shared = client.scatter(variant, broadcast=True, hash=False)
    work = [[(i, values[i]) for i in b] for b in batches(n, size)]
    futures = client.map(evaluate_batch, work, variant=shared, params=tuple(params), pure=False)
    results, done = [], 0
    for fut in as_completed(futures):
        part = fut.result()
        results += part
        done += len(part)
        if progress:
            progress(done, n)
    wall = time.perf_counter() - t0
    out_cols = output_columns(variant.actuators, variant.modal.n_gimbal_modes)
    addr = client.scheduler.address
    return SweepRun(_rows(results, params, values, out_cols), [p.column for p in params], out_cols, wall, n_w, addr)


@contextlib.contextmanager
def dask_client(scheduler: str | None = None, workers: int = 2):
    """A ``distributed.Client``: to the running scheduler at ``scheduler``, or to a new
    LocalCluster of ``workers`` processes with one thread each (closed on exit)."""
    from distributed import Client, LocalCluster

    if scheduler:
        with Client(scheduler) as c:
            yield c
        return
    with LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=None) as cl, \
            Client(cl) as c:
        yield c
