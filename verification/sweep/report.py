"""The sweep's outputs: the table (Parquet and CSV), the octave verdict and its HTML page (the
verification report's templates, ``sweep.html.j2``).

Table: one row per sample, every input and output; each column name carries its unit
(``"phase_margin[E1-pitch] [deg]"``), and the Parquet schema metadata holds the units and the
sweep's settings as JSON (key ``masv_sweep``).  The CSV has the same columns.

The paper (Section 5) states that the RS-25 servoloop tolerates load resonances "roughly one
octave, between about 6 Hz and 12 Hz".  :func:`octave_verdict` checks it on the sweep.  The rule:

* a sample is **tolerated** when its closed loop is stable (every eigenvalue in the left half
  plane, ``masv.metrics``) and every actuator's loop-break margins meet the requirement: least
  gain margin >= ``required_gm_db`` and least phase margin >= ``required_pm_deg``.  The margins
  are distances of the crossings from -1, the minimum over all crossings (``masv.margins``):
  >= 0, and continuous in the parameters, so neighbouring samples no longer flip sign at a
  near-tie of two crossovers.  The default requirement is the classic flight-control one,
  6 dB and 30 deg (:data:`REQUIRED_GM_DB`, :data:`REQUIRED_PM_DEG`; not from the paper, which
  states no number; a spec may set ``[sweep] required_gain_margin_db`` and
  ``required_phase_margin_deg``, 0 for "stable, with any margin");
* the **tolerated range** is the widest interval of sampled ``f_L`` without a failing sample;
  each of its edges is bracketed by the failing sample below (above) it and the range's first
  (last) sample: the edge lies in that bracket, whose width is the verdict's **resolution**
  there (``lower_edge_hz``, ``upper_edge_hz``; None where no sample fails on that side);
* the claim **holds strictly** when the sweep reaches both ends of the band and every sample in
  6-12 Hz is tolerated, and **holds** ("about") when that is so on the band narrowed by
  :data:`ABOUT` at each end.  The smallest margins inside the band are reported.
"""
from __future__ import annotations

import io
import json
import math
from datetime import datetime, timezone
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure
from matplotlib.ticker import MaxNLocator

from masv.plots import caption_of, captioned

from ..report.formatting import CHECK_COLUMNS, SEVERITY_WORDS, sig
from ..report.html_report import FIGURE_DPI, figure_view, render_page
from ..tolerances import REQUIRED_GAIN_MARGIN_DB, REQUIRED_PHASE_MARGIN_DEG
from .engine import col

#: The paper's tolerated band of load resonances, Hz (Section 5).
OCTAVE_HZ = (6.0, 12.0)
#: "about 6 Hz and 12 Hz": the verdict also reads the band narrowed by this fraction at each end.
ABOUT = 0.1
#: The default margin requirement of a tolerated sample (module docstring), dB and deg.
REQUIRED_GM_DB = REQUIRED_GAIN_MARGIN_DB
REQUIRED_PM_DEG = REQUIRED_PHASE_MARGIN_DEG

F_L = col("lowest_load_resonance", "Hz")
PM = col("least_phase_margin", "deg")
GM = col("least_gain_margin", "dB")
STABLE = col("stable", "bool")


def write_table(run, out_dir, metadata: dict) -> tuple[Path, Path]:
    """``sweep.parquet`` and ``sweep.csv`` in ``out_dir``; returns both paths."""
    import pandas as pd
    import pyarrow as pa
    import pyarrow.parquet as pq

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    cols = ["sample"] + run.input_columns + run.output_columns + ["error"]
    df = pd.DataFrame(run.rows, columns=cols)
    units = {c: (c.rsplit(" [", 1)[1][:-1] if c.endswith("]") else "") for c in cols}
    table = pa.Table.from_pandas(df, preserve_index=False)
    meta = dict(table.schema.metadata or {})
    meta[b"masv_sweep"] = json.dumps({"units": units, **metadata}, default=str).encode()
    table = table.replace_schema_metadata(meta)
    pq_path, csv_path = out / "sweep.parquet", out / "sweep.csv"
    pq.write_table(table, pq_path)
    df.to_csv(csv_path, index=False)
    return pq_path, csv_path


def _good(r, required_pm_deg=REQUIRED_PM_DEG, required_gm_db=REQUIRED_GM_DB) -> bool:
    return r[PM] >= required_pm_deg and r[GM] >= required_gm_db and bool(r[STABLE])


def _ok(rows) -> list:
    return [r for r in rows if not r["error"]]


def octave_verdict(rows, band_hz=OCTAVE_HZ, required_pm_deg: float = REQUIRED_PM_DEG,
                   required_gm_db: float = REQUIRED_GM_DB) -> dict:
    """The load-resonance range the loop tolerates and the verdict on the band (module docstring).

    ``tolerated_range_hz``: the widest interval of sampled ``f_L`` without a failing sample;
    ``lower_edge_hz`` / ``upper_edge_hz``: ``[failing f_L, tolerated f_L]`` brackets of its edges
    (the resolution is their width), None where nothing fails on that side; ``holds_strict``:
    every sample in the band tolerated and the band reached at both ends (within :data:`ABOUT`);
    ``holds``: the same on the band narrowed by :data:`ABOUT` at each end; ``min_pm_deg`` /
    ``min_gm_db`` inside the band."""
    ok = _ok(rows)
    req = {"required_pm_deg": float(required_pm_deg), "required_gm_db": float(required_gm_db)}
    if not ok:
        return {"holds": False, "holds_strict": False, "reason": "no successful sample", **req}
    f = np.array([r[F_L] for r in ok])
    good = np.array([_good(r, required_pm_deg, required_gm_db) for r in ok])
    order = np.argsort(f, kind="stable")
    f, good = f[order], good[order]
    best, start = None, None
    for k in range(f.size + 1):
        if k < f.size and good[k]:
            start = k if start is None else start
        elif start is not None:
            lo_k, hi_k = start, k - 1
            if best is None or f[hi_k] - f[lo_k] > f[best[1]] - f[best[0]]:
                best = (lo_k, hi_k)
            start = None
    in_band = [r for r in ok if band_hz[0] <= r[F_L] <= band_hz[1]]
    covered = bool(f.size and f[0] <= band_hz[0] * (1 + ABOUT) and f[-1] >= band_hz[1] / (1 + ABOUT))
    out = {"band_hz": list(band_hz), **req, "samples": int(f.size), "sampled_f_L_hz": [float(f[0]), float(f[-1])],
           "failing_samples": int(np.sum(~good)), "band_sampled": covered,
           "samples_in_band": len(in_band)}
    if best is None:
        out.update(tolerated_range_hz=None, lower_edge_hz=None, upper_edge_hz=None, holds=False, holds_strict=False)
    else:
        lo, hi = float(f[best[0]]), float(f[best[1]])
        out["tolerated_range_hz"] = [lo, hi]
        # the edges: between the failing neighbour and the range's end sample (the resolution)
        out["lower_edge_hz"] = [float(f[best[0] - 1]), lo] if best[0] > 0 else None
        out["upper_edge_hz"] = [hi, float(f[best[1] + 1])] if best[1] + 1 < f.size else None
        about = [r for r in ok if band_hz[0] * (1 + ABOUT) <= r[F_L] <= band_hz[1] / (1 + ABOUT)]
        out["holds_strict"] = bool(covered and all(_good(r, required_pm_deg, required_gm_db) for r in in_band))
        out["holds"] = bool(covered and all(_good(r, required_pm_deg, required_gm_db) for r in about))
    if in_band:
        i_pm = min(in_band, key=lambda r: r[PM])
        i_gm = min(in_band, key=lambda r: r[GM])
        out.update(min_pm_deg=float(i_pm[PM]), min_pm_at_f_L_hz=float(i_pm[F_L]),
                   min_gm_db=float(i_gm[GM]), min_gm_at_f_L_hz=float(i_gm[F_L]))
    return out


def verdict_text(v: dict) -> str:
    if "reason" in v:
        return f"octave claim not checked: {v['reason']}"
    lo, hi = v["band_hz"]
    rng = v.get("tolerated_range_hz")
    req = f"stable, gain margin >= {v['required_gm_db']:g} dB, phase margin >= {v['required_pm_deg']:g} deg"
    s = (f"Paper claim: load resonances tolerated over about {lo:g}-{hi:g} Hz.  The sweep sampled f_L "
         f"{v['sampled_f_L_hz'][0]:.2f}-{v['sampled_f_L_hz'][1]:.2f} Hz ({v['samples']} samples, "
         f"{v['samples_in_band']} in the band); tolerated means {req} on every actuator.  ")

    def edge(e, side):
        return (f"the {side} edge lies between {e[0]:.2f} and {e[1]:.2f} Hz (resolution {abs(e[1] - e[0]):.2f} Hz)"
                if e else f"no sample fails {'below' if side == 'lower' else 'above'}")
    s += (f"Tolerated for f_L {rng[0]:.2f}-{rng[1]:.2f} Hz: {edge(v['lower_edge_hz'], 'lower')}, "
          f"{edge(v['upper_edge_hz'], 'upper')}." if rng else "No sampled f_L is tolerated.")
    if "min_pm_deg" in v:
        s += (f"  Within {lo:g}-{hi:g} Hz the smallest phase margin is {v['min_pm_deg']:.1f} deg (at f_L "
              f"{v['min_pm_at_f_L_hz']:.2f} Hz) and the smallest gain margin {v['min_gm_db']:.1f} dB (at "
              f"{v['min_gm_at_f_L_hz']:.2f} Hz).")
    if not v["band_sampled"]:
        return s + ("  Verdict: NOT CHECKED: the sweep does not reach both ends of the band (widen the "
                    "load-stiffness scale).")
    lo_a, hi_a = lo * (1 + ABOUT), hi / (1 + ABOUT)
    if v["holds_strict"]:
        return s + f"  Verdict: HOLDS over {lo:g}-{hi:g} Hz."
    if v["holds"]:
        return s + (f"  Verdict: HOLDS over about {lo:g}-{hi:g} Hz ({lo_a:.1f}-{hi_a:.1f} Hz), not strictly over "
                    f"{lo:g}-{hi:g} Hz.")
    return s + f"  Verdict: DOES NOT HOLD on this sweep (not even over {lo_a:.1f}-{hi_a:.1f} Hz)."



# -- figures ----------------------------------------------------------------------------------

def margins_figure(rows, band_hz=OCTAVE_HZ, required_pm_deg=REQUIRED_PM_DEG, required_gm_db=REQUIRED_GM_DB) -> Figure:
    """The least gain and phase margins of every sample against its lowest load resonance."""
    ok = _ok(rows)
    f = np.array([r[F_L] for r in ok])
    fig = Figure(figsize=(7, 6), layout="constrained")
    axs = fig.subplots(2, 1, sharex=True)
    good = np.array([_good(r, required_pm_deg, required_gm_db) for r in ok], bool)
    for ax, c, lab, req, unit in ((axs[0], GM, "least gain margin, dB", required_gm_db, "dB"),
                                  (axs[1], PM, "least phase margin, deg", required_pm_deg, "deg")):
        y = np.array([r[c] for r in ok])
        fin = np.isfinite(y)
        ax.axvspan(*band_hz, color="0.9", label=f"paper: {band_hz[0]:g}-{band_hz[1]:g} Hz")
        ax.axhline(req, color="k", lw=0.8, ls="--", label=f"required: {req:g} {unit}")
        ax.scatter(f[fin & good], y[fin & good], s=10, c="tab:blue", label="tolerated")
        ax.scatter(f[fin & ~good], y[fin & ~good], s=10, c="tab:red", label="not tolerated")
        ax.set_ylabel(lab)
        ax.grid(alpha=0.3)
        ax.legend(loc="best", fontsize=8)
    axs[1].set_xlabel("lowest load-resonance frequency f_L, Hz")
    fig.suptitle("loop-break margins against load resonance (all actuators, least)")
    return captioned(fig, "Least loop-break gain margin (top) and phase margin (bottom) over all actuators against "
                          "each sample's lowest load-resonance frequency f_L; a margin is the distance of the "
                          "crossings from -1, the least over crossings.  Blue: a tolerated sample; red: not tolerated "
                          f"(a margin below the requirement, dashed: {required_gm_db:g} dB / {required_pm_deg:g} deg, "
                          f"or an unstable loop).  Grey band: the paper's {band_hz[0]:g}-{band_hz[1]:g} Hz.")


def histograms_figure(rows) -> Figure:
    """Distributions of the least margins, the lowest load resonance and the least damping ratio."""
    ok = _ok(rows)
    cols = [(PM, "least phase margin, deg"), (GM, "least gain margin, dB"), (F_L, "lowest load resonance, Hz"),
            (col("least_damping_ratio", "1"), "least damping ratio (below 50 Hz)")]
    fig = Figure(figsize=(8, 5.5), layout="constrained")
    axs = fig.subplots(2, 2)
    for ax, (c, lab) in zip(axs.flat, cols):
        y = np.array([r[c] for r in ok], float)
        y = y[np.isfinite(y)]
        ax.hist(y, bins=min(30, max(5, y.size // 3)) if y.size else 5, color="tab:blue", alpha=0.8)
        ax.set_xlabel(lab)
        ax.set_ylabel("samples")
        ax.yaxis.set_major_locator(MaxNLocator(integer=True))
        ax.grid(alpha=0.3)
    return captioned(fig, f"Distributions over the {len(ok)} samples that could be built: the least phase and gain "
                          "margins over all actuators, the lowest load-resonance frequency and the least closed-loop "
                          "damping ratio below 50 Hz (number of samples per bin).")


def _png(fig) -> bytes:
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=FIGURE_DPI)
    return buf.getvalue()


# -- HTML -------------------------------------------------------------------------------------

def headline(verdict: dict, verification: dict) -> tuple[str, str]:
    """(css class, text) of the sweep page's verdict: the octave claim, and the worst samples' cross-checks."""
    if "reason" in verdict or not verdict.get("band_sampled"):
        cls, text = "error", "OCTAVE CLAIM NOT CHECKED"
    else:
        lo, hi = verdict["band_hz"]
        if verdict["holds_strict"]:
            cls, text = "pass", f"OCTAVE CLAIM HOLDS OVER {lo:g}-{hi:g} Hz"
        elif verdict["holds"]:
            cls, text = "pass", f"OCTAVE CLAIM HOLDS OVER ABOUT {lo:g}-{hi:g} Hz"
        else:
            cls, text = "fail", "OCTAVE CLAIM DOES NOT HOLD ON THIS SWEEP"
    bad = sum(not v["passed"] for v in verification.values())
    if bad:
        cls, text = "fail", text + f", CROSS-CHECK FAILED ON {bad} WORST SAMPLE{'S' if bad != 1 else ''}"
    return cls, text


def _fmt(x) -> str:
    if isinstance(x, (bool, np.bool_)):
        return "yes" if x else "NO"
    if isinstance(x, float):
        return "nan" if math.isnan(x) else (str(x) if math.isinf(x) else f"{x:.5g}")
    return str(x)


def _cell(x) -> dict:
    return {"text": _fmt(x), "num": isinstance(x, (int, float, np.number)) and not isinstance(x, (bool, np.bool_))}


def _sample_view(i: int, v: dict) -> dict:
    rows = [{"cells": [c["id"], c["quantity"], f"{_fmt(c['reference']['value'])} ({c['reference']['formulation']})",
                       f"{_fmt(c['compared']['value'])} ({c['compared']['formulation']})", sig(c["error"], 2),
                       "<= " + sig(c["tolerance"], 2), "PASS" if c["passed"] else "FAIL"],
             "note": c.get("note", ""), "passed": bool(c["passed"])} for c in v["checks"]]
    caps = v.get("captions", {})
    return {"index": i, "passed": v["passed"], "error": v["error"], "rows": rows, "n_checks": len(rows),
            "n_passed": sum(r["passed"] for r in rows),
            "findings": [{"severity": fd["severity"], "word": SEVERITY_WORDS.get(fd["severity"], "FINDING"),
                          "text": fd["text"]} for fd in v["findings"]],
            "figures": [figure_view(name, png, f"sample {i}: " + (caps.get(name) or name))
                        for name, png in v["figures"].items()]}


def page_html(run, verdict: dict, worst: list, verification: dict, meta: dict, command: str = "") -> str:
    """The sweep page (the report's templates): verdict, margins against f_L, histograms, the worst
    samples and their cross-checks."""
    n_err = sum(1 for r in run.rows if r["error"])
    n_unst = sum(1 for r in run.rows if not r["error"] and not r[STABLE])
    req = (verdict.get("required_pm_deg", REQUIRED_PM_DEG), verdict.get("required_gm_db", REQUIRED_GM_DB))
    figs = [figure_view("margins against load resonance", *_rendered(margins_figure(run.rows, OCTAVE_HZ, *req))),
            figure_view("histograms", *_rendered(histograms_figure(run.rows)))]
    keys = ["sample"] + run.input_columns + [PM, GM, F_L, col("least_damping_ratio", "1"), STABLE]
    table = {"columns": keys + ["verification"],
             "rows": [[_cell(run.rows[i][k]) for k in keys] + [_cell(
                 ("pass" if verification[i]["passed"] else "FAIL" + (f": {verification[i]['error']}"
                                                                     if verification[i]["error"] else ""))
                 if i in verification else "not rebuilt")] for i in worst]}
    cls, text = headline(verdict, verification)
    return render_page(
        "sweep.html.j2", title="MASV parameter sweep report", verdict_class=cls, verdict_text=text,
        summary_line=verdict_text(verdict), created=datetime.now(timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ"),
        schema="", command=command or f"masv sweep --case {meta['case']}", case=meta["case"],
        description=(f"{len(run.rows)} samples ({meta['method']}, seed {meta['seed']}), {n_err} failed to build; "
                     f"{run.n_workers} Dask worker(s) at {run.scheduler}, {run.wall_s:.1f} s.  Parameters: "
                     + ", ".join(run.input_columns) + "."),
        n_samples=len(run.rows), n_error=n_err, n_unstable=n_unst,
        n_not_tolerated=sum(1 for r in _ok(run.rows) if not _good(r, *req)),
        n_verified=len(verification), n_verify_failed=sum(not v["passed"] for v in verification.values()),
        figures=figs, metric=meta["metric"], t=table, columns=CHECK_COLUMNS,
        samples=[_sample_view(i, verification[i]) for i in worst if i in verification])


def _rendered(fig) -> tuple[bytes, str]:
    return _png(fig), caption_of(fig)


def write_html(path, text: str) -> Path:
    """Write the page ``text`` (:func:`page_html`) to ``path``."""
    path = Path(path)
    path.write_text(text, encoding="utf-8")
    return path
