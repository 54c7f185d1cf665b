"""``masv sweep``: a dispersion or design-space sweep of a case's MASV model on Dask.

    masv sweep --case NAME --spec sweep.toml [--samples N] [--scheduler ADDRESS] [--workers K]
               [--out DIR] [--quick] [--verify-worst K] [--metric NAME]

Every input is validated before the FEM is built (exit 2 naming the field).  Writes
``sweep.parquet``, ``sweep.csv``, ``sweep.html`` (self-contained) and ``sweep.json`` (verdict,
worst samples and their verification) into ``--out``.  Exit 0 when the worst samples' cross-checks
pass, 1 when one fails (unstable samples or margins below the requirement are results, shown in
the verdict).
Progress (a bar) goes to stderr.  An interrupted sweep (Ctrl-C, a kill, a lost scheduler) keeps its
completed samples (:mod:`verification.sweep.checkpoint`): the same command resumes it and writes
the table an uninterrupted run writes.
"""
from __future__ import annotations

import dataclasses
import os
import sys
import time
from pathlib import Path

from masv.validation import ValidationError

#: Worker processes of the local cluster by default, and at most per core of the machine.
DEFAULT_WORKERS = 2
MAX_WORKERS_PER_CORE = 4


class ProgressBar:
    """A text progress bar on stderr, redrawn as batches complete."""

    def __init__(self, stream=None, width: int = 30):
        self.stream, self.width, self.t0 = stream or sys.stderr, width, time.perf_counter()

    def __call__(self, done: int, total: int) -> None:
        el = time.perf_counter() - self.t0
        k = int(self.width * done / max(total, 1))
        left = f", about {el * (total - done) / done:.0f} s left" if done else ""
        self.stream.write(f"\r  [{'#' * k}{'.' * (self.width - k)}] {done}/{total} samples, {el:.0f} s{left}   ")
        if done >= total:
            self.stream.write("\n")
        self.stream.flush()


def _validate_args(args) -> None:
    """Every option of ``masv sweep`` before the spec is read (exit 2 naming the option)."""
    from ..commands_common import SWEEP_FILES, check_input_file, check_out_dir, check_scheduler
    from ..preflight import single_case

    single_case(args)
    if args.samples is not None and args.samples < 1:
        raise ValidationError("--samples", f"expected a positive number of samples, got {args.samples}")
    if args.workers is not None and args.scheduler is not None:
        raise ValidationError("--workers", "sets the worker processes of the local cluster; with --scheduler the "
                                           "running cluster's own workers evaluate the sweep: leave one of them out")
    args.workers = DEFAULT_WORKERS if args.workers is None else args.workers
    if not 1 <= args.workers <= MAX_WORKERS_PER_CORE * (os.cpu_count() or 1):
        raise ValidationError("--workers", f"expected 1 to {MAX_WORKERS_PER_CORE * (os.cpu_count() or 1)} worker "
                                           f"processes ({MAX_WORKERS_PER_CORE} per core of this machine's "
                                           f"{os.cpu_count() or 1}: each is a Python process with numpy, scipy and "
                                           f"MASV loaded), got {args.workers}")
    if args.verify_worst is not None and args.verify_worst < 0:
        raise ValidationError("--verify-worst", f"expected a number >= 0, got {args.verify_worst}")
    check_input_file(args.spec, "--spec")
    check_out_dir(args.out, args.force, SWEEP_FILES, {"--spec": args.spec, "--config": args.config})
    if args.scheduler is not None:
        check_scheduler(args.scheduler)


def _checkpoint(case, quick, params, values, variant, say):
    """The sweep's store of completed samples (:mod:`verification.sweep.checkpoint`), announced
    when an interrupted run left samples in it."""
    from .checkpoint import Checkpoint, sweep_key
    from .engine import output_columns

    cols = output_columns(variant.actuators, variant.modal.n_gimbal_modes)
    saved = Checkpoint(sweep_key(case, quick, params, values, cols))
    kept = sum(len(p[0]) for p in saved.load(len(values), len(cols)))
    if kept:
        say(f"resuming: {kept} of {len(values)} samples were completed by an interrupted run of this sweep "
            f"(kept in {saved.dir}); evaluating the other {len(values) - kept}")
    return saved


def cmd_sweep(args) -> int:
    from ..checkpoint import kept_on_interrupt
    from ..cli import _cases, dumps
    from . import report
    from .engine import dask_client, run_dask
    from .sampling import sample_table
    from ..report.publish import publish_tree
    from .spec import METRICS, check_against_case, check_rows, load_spec
    from .variant import structural_variant
    from .worst import verify_worst, worst_indices

    _validate_args(args)
    spec = load_spec(args.spec)
    if args.samples is not None:
        check_rows(spec, args.samples, "--samples")
    if args.metric is not None and args.metric not in METRICS:
        raise ValidationError("--metric", f"expected one of {list(METRICS)}, got {args.metric!r}")
    case = _cases(args)[0]
    check_against_case(spec, case)
    metric = args.metric or spec.metric
    k_worst = spec.verify_worst if args.verify_worst is None else args.verify_worst
    settings = case.settings(args.quick)
    params, values = sample_table(spec, args.samples)
    say = lambda s: print(s, file=sys.stderr, flush=True)
    say(f"== sweep of {case.name} ({'quick' if args.quick else 'default'} settings): {len(values)} samples, "
        f"{len(params)} parameters ({spec.method}, seed {spec.seed})")
    say("structural variant: FEM and modal data, once" if case.kind == "fem" else "structural variant: simplex modal data")
    variant = structural_variant(case, settings, progress=say)
    saved = _checkpoint(case, args.quick, params, values, variant, say)
    if args.scheduler is None and args.workers > (os.cpu_count() or 1):
        say(f"warning: --workers {args.workers} on a machine of {os.cpu_count()} cores: the workers share the "
            "cores (no faster than one per core, and each holds its own memory)")
    with dask_client(args.scheduler, args.workers) as client, kept_on_interrupt(saved, say, "samples", "the sweep"):
        say(f"Dask: {len(client.scheduler_info()['workers'])} worker(s) at {client.scheduler.address}")
        run = run_dask(variant, params, values, client=client, progress=ProgressBar(), checkpoint=saved)
        worst = worst_indices(run.rows, metric, k_worst)
        verification = {}
        if worst:
            say(f"rebuilding the {len(worst)} worst sample(s) by {metric} "
                + ("in Exudyn (V6-V9)" if case.kind == "fem" else "(simplex: V1, V2)"))
            verification = verify_worst(client, case, settings, variant, params, values, run.rows, worst, progress=say)
    verdict = report.octave_verdict(run.rows, required_pm_deg=spec.required_phase_margin_deg,
                                    required_gm_db=spec.required_gain_margin_db)
    meta = {"case": case.name, "quick": bool(args.quick), "samples": len(values), "method": spec.method,
            "seed": spec.seed, "metric": metric, "spec": str(args.spec),
            "required_gain_margin_db": spec.required_gain_margin_db,
            "required_phase_margin_deg": spec.required_phase_margin_deg, "parameters": [dataclasses.asdict(p) for p in params],
            "workers": run.n_workers, "scheduler": run.scheduler, "wall_s": run.wall_s}
    summary = {**meta, "verdict": verdict, "verdict_text": report.verdict_text(verdict),
               "worst": [{"sample": i, **{k: v for k, v in run.rows[i].items()}} for i in worst],
               "verification": {str(i): {k: v for k, v in r.items() if k != "figures"} for i, r in verification.items()}}

    def build(d: Path) -> None:
        report.write_table(run, d, meta)
        report.write_html(d / "sweep.html", report.page_html(run, verdict, worst, verification, meta,
                                                               "masv " + " ".join(sys.argv[1:])))
        (d / "sweep.json").write_text(dumps(summary) + "\n", encoding="utf-8")

    out = publish_tree(args.out, build, kind="sweep", force=args.force, progress=say)
    saved.remove()                               # published: nothing left to resume
    pq_path, csv_path, html_path = out / "sweep.parquet", out / "sweep.csv", out / "sweep.html"
    n_err = sum(1 for r in run.rows if r["error"])
    n_unst = sum(1 for r in run.rows if not r["error"] and not r[report.STABLE])
    print(f"{case.name}: {len(run.rows)} samples in {run.wall_s:.1f} s on {run.n_workers} worker(s)"
          + (f", {n_err} could not be built" if n_err else "")
          + (f"; {n_unst} UNSTABLE (closed-loop eigenvalue in the right half plane)" if n_unst else ""))
    print(report.verdict_text(verdict))
    for i in worst:
        r = run.rows[i]
        v = verification.get(i)
        print(f"  worst sample {i}: " + ", ".join(f"{c} = {r[c]:.4g}" for c in run.input_columns)
              + f"; least PM {r[report.PM]:.2f} deg, least GM {r[report.GM]:.2f} dB, f_L {r[report.F_L]:.3f} Hz"
              + ("" if v is None else f"; rebuilt: {sum(c['passed'] for c in v['checks'])}/{len(v['checks'])} checks pass"
                 + (f" ({v['error']})" if v["error"] else "")))
    print(f"table: {pq_path} and {csv_path}\nreport: {html_path}")
    return 0 if all(v["passed"] for v in verification.values()) else 1


def add_parser(sub, case_args) -> None:
    """Register ``sweep`` on the ``masv`` subparsers (``case_args`` adds --case/--config/--quick)."""
    s = sub.add_parser("sweep", help="dispersion / design sweep of the MASV model on Dask; the worst samples verified")
    case_args(s)          # one case: a repeated --case is refused
    s.add_argument("--spec", required=True, help="sweep TOML: [sweep] and [[parameter]] tables")
    s.add_argument("--samples", type=int, default=None,
                   help="continuous samples (overrides the spec's); with the grid at most 200,000 rows")
    s.add_argument("--scheduler", default=None, help="address of a running Dask scheduler (tcp://host:8786), "
                                                     "which must accept a connection within 3 s; default: a "
                                                     "LocalCluster on this machine")
    s.add_argument("--workers", type=int, default=None,
                   help=f"LocalCluster worker processes, one thread each (default {DEFAULT_WORKERS}; more than the "
                        "machine's cores is allowed with a warning: they compete for the cores); not with --scheduler")
    s.add_argument("--out", default="masv-sweep",
                   help="output directory (default ./masv-sweep); like `masv verify --out`, a directory masv wrote "
                        "is replaced once the new one is complete, any other non-empty one is refused before the work")
    s.add_argument("--force", action="store_true",
                   help="write into an --out directory masv did not write: its files are added, no other file is "
                        "touched or replaced")
    s.add_argument("--verify-worst", type=int, default=None, help="K worst samples rebuilt and verified (spec's default)")
    s.add_argument("--metric", default=None, help="ranking of the worst samples (spec's default)")
    s.set_defaults(func=cmd_sweep)
