"""The sweep's outputs: the table (Parquet and CSV), the octave verdict and an HTML section.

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

import base64
import html
import io
import json
import math
from pathlib import Path

import numpy as np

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

def _img(fig) -> str:
    import matplotlib.pyplot as plt

    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=90)
    plt.close(fig)
    return base64.b64encode(buf.getvalue()).decode()


def margins_figure(rows, band_hz=OCTAVE_HZ, required_pm_deg=REQUIRED_PM_DEG, required_gm_db=REQUIRED_GM_DB):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    ok = _ok(rows)
    f = np.array([r[F_L] for r in ok])
    fig, axs = plt.subplots(2, 1, figsize=(7, 6), sharex=True)
    good = np.array([_good(r, required_pm_deg, required_gm_db) for r in ok], bool)
    for ax, c, lab, req in ((axs[0], GM, "least gain margin, dB", required_gm_db),
                            (axs[1], PM, "least phase margin, deg", required_pm_deg)):
        y = np.array([r[c] for r in ok])
        fin = np.isfinite(y)
        ax.axvspan(*band_hz, color="0.9", label=f"paper: {band_hz[0]:g}-{band_hz[1]:g} Hz")
        ax.axhline(req, color="k", lw=0.8, ls="--", label=f"required: {req:g}")
        ax.scatter(f[fin], y[fin], s=10, c=np.where(good[fin], "tab:blue", "tab:red"))
        ax.set_ylabel(lab)
        ax.grid(alpha=0.3)
    axs[0].legend(loc="best", fontsize=8)
    axs[1].set_xlabel("lowest load-resonance frequency f_L, Hz")
    fig.suptitle("loop-break margins against load resonance (all actuators, least)")
    fig.tight_layout()
    return fig


def histograms_figure(rows):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    ok = _ok(rows)
    cols = [(PM, "least phase margin, deg"), (GM, "least gain margin, dB"), (F_L, "lowest load resonance, Hz"),
            (col("least_damping_ratio", "1"), "least damping ratio (below 50 Hz)")]
    fig, axs = plt.subplots(2, 2, figsize=(8, 5.5))
    for ax, (c, lab) in zip(axs.flat, cols):
        y = np.array([r[c] for r in ok], float)
        y = y[np.isfinite(y)]
        ax.hist(y, bins=min(30, max(5, y.size // 3)) if y.size else 5, color="tab:blue", alpha=0.8)
        ax.set_xlabel(lab)
        ax.grid(alpha=0.3)
    fig.tight_layout()
    return fig


# -- HTML -------------------------------------------------------------------------------------

def _fmt(x) -> str:
    if isinstance(x, (bool, np.bool_)):
        return "yes" if x else "NO"
    if isinstance(x, float):
        return "nan" if math.isnan(x) else (str(x) if math.isinf(x) else f"{x:.5g}")
    return html.escape(str(x))


def _table(columns, rows) -> str:
    head = "".join(f"<th>{html.escape(c)}</th>" for c in columns)
    body = "".join("<tr>" + "".join(f"<td>{_fmt(v)}</td>" for v in r) + "</tr>" for r in rows)
    return f"<div class='scroll'><table><tr>{head}</tr>{body}</table></div>"


def html_section(run, verdict: dict, worst: list, verification: dict, meta: dict) -> str:
    """The sweep section: verdict, margins against f_L, histograms, worst table, their checks."""
    n_err = sum(1 for r in run.rows if r["error"])
    n_unst = sum(1 for r in run.rows if not r["error"] and not r[STABLE])
    parts = [f"<section id='sweep'><h2>Sweep: {html.escape(meta['case'])}</h2>",
             f"<p class='verdict {'pass' if verdict.get('holds') else 'fail'}'>{html.escape(verdict_text(verdict))}</p>",
             (f"<p class='finding critical'>{n_unst} of {len(run.rows)} samples are UNSTABLE (a closed-loop "
              "eigenvalue in the right half plane).</p>" if n_unst else ""),
             f"<p>{len(run.rows)} samples ({html.escape(meta['method'])}, seed {meta['seed']}), {n_err} failed to "
             f"build; {run.n_workers} Dask worker(s) at {html.escape(run.scheduler)}, {run.wall_s:.1f} s. Parameters: "
             + ", ".join(html.escape(c) for c in run.input_columns) + ".</p>",
             f"<figure><img alt='margins against load resonance' src='data:image/png;base64,"
             f"{_img(margins_figure(run.rows, OCTAVE_HZ, verdict.get('required_pm_deg', REQUIRED_PM_DEG), verdict.get('required_gm_db', REQUIRED_GM_DB)))}'>"
             "<figcaption>Least loop-break gain and phase margins over all actuators (distance of the crossings from "
             "-1, the least over crossings) against the lowest load-resonance frequency; red: a sample not tolerated "
             "(a margin below the requirement, dashed, or an unstable loop).</figcaption></figure>",
             f"<figure><img alt='histograms' src='data:image/png;base64,{_img(histograms_figure(run.rows))}'>"
             "<figcaption>Distributions over the sweep.</figcaption></figure>"]
    keys = ["sample"] + run.input_columns + [PM, GM, F_L, col("least_damping_ratio", "1"), STABLE]
    parts.append(f"<h3>Worst samples by {html.escape(meta['metric'])}</h3>")
    parts.append(_table(keys + ["verification"], [[run.rows[i][k] for k in keys] + [
        ("pass" if verification[i]["passed"] else "FAIL" + (f": {verification[i]['error']}" if verification[i]["error"] else ""))
        if i in verification else "not rebuilt"] for i in worst]))
    for i in worst:
        if i not in verification:
            continue
        v = verification[i]
        parts.append(f"<details {'open' if not v['passed'] else ''}><summary>sample {i}: "
                     f"{sum(c['passed'] for c in v['checks'])}/{len(v['checks'])} checks pass"
                     + (f", error {html.escape(v['error'])}" if v["error"] else "") + "</summary>")
        parts.append(_table(["id", "quantity", "reference", "compared", "error", "tolerance", "passed"],
                            [[c["id"], c["quantity"], f"{_fmt(c['reference']['value'])} ({c['reference']['formulation']})",
                              f"{_fmt(c['compared']['value'])} ({c['compared']['formulation']})", c["error"],
                              c["tolerance"], bool(c["passed"])] for c in v["checks"]]))
        for fd in v["findings"]:
            parts.append(f"<p class='finding {html.escape(fd['severity'])}'>{html.escape(fd['severity'])}: "
                         f"{html.escape(fd['text'])}</p>")
        for name, png in v["figures"].items():
            parts.append(f"<figure><img alt='{html.escape(name)}' src='data:image/png;base64,"
                         f"{base64.b64encode(png).decode()}'><figcaption>sample {i}: {html.escape(name)}</figcaption></figure>")
        parts.append("</details>")
    parts.append("</section>")
    return "\n".join(parts)


STYLE = """body{font-family:sans-serif;max-width:60em;margin:auto;padding:0 1em}img{max-width:100%}
.scroll{overflow-x:auto}table{border-collapse:collapse;font-size:85%}td,th{border:1px solid #ccc;padding:2px 5px}
.verdict{font-weight:bold;padding:.5em}.pass{background:#e6f4e6}.fail{background:#fbe3e3}
.finding.critical{color:#a00;font-weight:bold}"""


def write_html(path, section: str, title: str) -> Path:
    path = Path(path)
    path.write_text(f"<!DOCTYPE html><html><head><meta charset='utf-8'><meta name='viewport' "
                    f"content='width=device-width, initial-scale=1'><title>{html.escape(title)}</title>"
                    f"<style>{STYLE}</style></head><body>{section}</body></html>\n", encoding="utf-8")
    return path
