"""The report a verification engineer signs: one self-contained HTML page (jinja2 templates).

Layout: the verdict first, with the critical findings (unstable eigenvalues, negative margins)
and the failing checks right under it, so an "ALL PASSED" never stands above an UNSTABLE finding;
then per case its findings and its checks grouped by verification id (V1-V11), each group with the
figures that support it (``CaseResult.figure_checks``) beside it, failing checks first; figures
with no id in a general section; settings, timings and provenance folded away (``<details>``).
Figures are embedded as base64 PNG data URIs, the CSS is inline: the page needs nothing else.
"""
from __future__ import annotations

import base64
import dataclasses
import io
import json
import struct

import jinja2
import numpy as np

from ..checks import CaseResult
from .formatting import (CHECK_COLUMNS, case_findings, cell, check_cells, figure_files, seconds, summary_line,
                         total_time, verdict)
from .results_json import json_safe

FIGURE_DPI = 110


@dataclasses.dataclass(frozen=True)
class RenderedFigure:
    """One figure as PNG bytes, with its name, report-relative path and the V-id it supports."""

    name: str
    rel: str
    png: bytes
    check_id: str = ""

    @property
    def size(self) -> tuple[int, int]:
        """(width, height) in pixels, from the PNG header."""
        return struct.unpack(">II", self.png[16:24])


def render_figures(results: list[CaseResult]) -> list[list[RenderedFigure]]:
    """Per case, every figure rendered to PNG (dpi ``FIGURE_DPI``) once: the page embeds these
    bytes and the report directory stores the same bytes as ``<case>/<figure>.png``."""
    out = []
    for case, pairs in zip(results, figure_files(results)):
        rendered = []
        for (name, rel), fig in zip(pairs, case.figures.values()):
            buf = io.BytesIO()
            fig.savefig(buf, dpi=FIGURE_DPI, format="png")
            rendered.append(RenderedFigure(name, rel, buf.getvalue(), str((case.figure_checks or {}).get(name, ""))))
        out.append(rendered)
    return out


_ENV = jinja2.Environment(loader=jinja2.PackageLoader("verification.report", "templates"),
                          autoescape=True, undefined=jinja2.StrictUndefined, trim_blocks=False,
                          keep_trailing_newline=True)


def _kv_rows(d: dict) -> list[tuple[str, str]]:
    return [(str(k), v if isinstance(v, str) else json.dumps(json_safe(v), ensure_ascii=False))
            for k, v in (d or {}).items()]


def _fig_view(f: RenderedFigure) -> dict:
    w, h = f.size
    return {"name": f.name, "check_id": f.check_id, "width": w, "height": h,
            "b64": base64.b64encode(f.png).decode("ascii")}


def _case_view(index: int, case: CaseResult, figs: list[RenderedFigure]) -> dict:
    rows = [{"cells": check_cells(c), "note": c.note, "passed": c.passed, "id": c.id} for c in case.checks]
    order: list[str] = []
    for r in rows:
        if r["id"] not in order:
            order.append(r["id"])
    for f in figs:
        if f.check_id and f.check_id not in order:
            order.append(f.check_id)
    groups = []
    for vid in order:
        g_rows = [r for r in rows if r["id"] == vid]
        g_rows.sort(key=lambda r: r["passed"])             # failing first, otherwise in run order
        groups.append({"vid": vid, "rows": g_rows, "n_checks": len(g_rows),
                       "n_failed": sum(not r["passed"] for r in g_rows),
                       "figures": [_fig_view(f) for f in figs if f.check_id == vid]})
    groups.sort(key=lambda g: g["n_failed"] == 0)          # groups with a failing check first
    findings = case_findings(case)
    findings.sort(key=lambda f: {"critical": 0, "warning": 1, "info": 2}[f.severity])
    total = total_time(case)
    tables = []
    for tname, tab in (case.tables or {}).items():
        tables.append({"name": str(tname), "columns": [str(c) for c in tab.get("columns", [])],
                       "rows": [[{"text": cell(v), "num": isinstance(v, (int, float, np.number))
                                  and not isinstance(v, bool)} for v in row] for row in tab.get("rows", [])]})
    return {
        "index": index, "name": case.name, "status": case.status, "description": case.description,
        "error": case.error, "n_checks": len(case.checks), "n_failed": sum(not c.passed for c in case.checks),
        "n_critical": sum(f.severity == "critical" for f in findings),
        "total": seconds(total) if total is not None else "-",
        "timings": [(str(k), seconds(v)) for k, v in (case.timings or {}).items()],
        "settings": _kv_rows(case.settings), "provenance": _kv_rows(case.provenance),
        "findings": findings, "groups": groups, "tables": tables,
        "general_figures": [_fig_view(f) for f in figs if not f.check_id],
    }


def render_html(results: list[CaseResult], doc: dict, figures: list[list[RenderedFigure]] | None = None,
                page: dict | None = None) -> str:
    """The page for ``results`` (``doc`` is their results.json document; ``figures`` the output
    of ``render_figures``, rendered here when not given; ``page`` a command's own title and
    verdict, ``publish.write_report``)."""
    if figures is None:
        figures = render_figures(results)
    s = doc["summary"]
    vclass, vtext = (page["verdict_class"], page["verdict_text"]) if page else verdict(s)
    cases = [_case_view(i, c, f) for i, (c, f) in enumerate(zip(results, figures))]
    critical = [{"case": c["name"], "case_index": c["index"], "text": f.text, "check_id": f.check_id}
                for c in cases for f in c["findings"] if f.severity == "critical"]
    failing = [{"case": case.name, "case_index": i, "cells": check_cells(chk), "note": chk.note}
               for i, case in enumerate(results) for chk in case.checks if not chk.passed]
    errors = [{"case": case.name, "case_index": i, "first_line": (str(case.error).splitlines() or [""])[0]}
              for i, case in enumerate(results) if case.error is not None]
    prov = dict(doc.get("provenance") or {})
    packages = prov.pop("packages", {})
    return _ENV.get_template("report.html.j2").render(
        doc=doc, s=s, verdict_class=vclass, verdict_text=vtext, page=page,
        summary_line=page["summary_line"] if page else summary_line(s),
        critical=critical, failing=failing, errors=errors, cases=cases, columns=CHECK_COLUMNS,
        run_settings=_kv_rows(doc.get("settings") or {}), run_provenance=_kv_rows(prov),
        packages=_kv_rows(packages), css=_ENV.loader.get_source(_ENV, "report.css")[0])
