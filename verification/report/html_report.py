"""The report a verification engineer signs: one self-contained HTML page (jinja2 templates).

Layout: the verdict first, with the critical findings (unstable eigenvalues, negative margins)
and the failing checks right under it, so an "ALL PASSED" never stands above an UNSTABLE finding;
then the summary sections of the run (a :class:`Page`'s ``summaries``: the Green Run's term-by-term
section), then per case its findings (by severity, the words of ``formatting.SEVERITY_WORDS``) and
its checks grouped by verification id (V1-V13), each group with the figures that support it
(``CaseResult.figure_checks``) under its table, failing checks first; figures with no id in a
general section; settings, timings and provenance folded away (``<details>``).  Every figure has
its caption (``masv.plots.caption_of``; else its title) under it.  Tables wrap to the page's width and, on a
narrow screen, stack each row as label/value lines.  Figures are embedded as base64 PNG data URIs,
the CSS is inline: the page needs nothing else.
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
from .formatting import (CHECK_COLUMNS, SEVERITY_WORDS, case_findings, cell, check_cells, figure_files, seconds,
                         summary, summary_line, total_time, verdict)
from .results_json import json_safe

FIGURE_DPI = 110


@dataclasses.dataclass(frozen=True)
class RenderedFigure:
    """One figure as PNG bytes, with its name, report-relative path and the V-id it supports."""

    name: str
    rel: str
    png: bytes
    check_id: str = ""
    caption: str = ""

    @property
    def size(self) -> tuple[int, int]:
        """(width, height) in pixels, from the PNG header."""
        return struct.unpack(">II", self.png[16:24])


def render_figures(results: list[CaseResult]) -> list[list[RenderedFigure]]:
    """Per case, every figure rendered to PNG (dpi ``FIGURE_DPI``) once: the page embeds these
    bytes and the report directory stores the same bytes as ``<case>/<figure>.png``."""
    from masv.plots import caption_of          # (matplotlib only once there are figures to render)

    out = []
    for case, pairs in zip(results, figure_files(results)):
        rendered = []
        for (name, rel), fig in zip(pairs, case.figures.values()):
            buf = io.BytesIO()
            fig.savefig(buf, dpi=FIGURE_DPI, format="png")
            rendered.append(RenderedFigure(name, rel, buf.getvalue(), str((case.figure_checks or {}).get(name, "")),
                                           caption_of(fig) or _title_of(fig) or name))
        out.append(rendered)
    return out


def _title_of(fig) -> str:
    """A figure's suptitle or first axes title: the caption of a figure drawn without one."""
    titles = [fig.get_suptitle()] if hasattr(fig, "get_suptitle") else []
    titles += [ax.get_title() for ax in getattr(fig, "axes", [])]
    return next((t for t in titles if t), "")


@dataclasses.dataclass(frozen=True)
class Page:
    """What a page reports: its title, its verdict and which results summarise the others.

    ``verdict`` ``(css class, text)`` and ``summary_line`` replace the checks' verdict (None: keep
    it); ``summaries`` names results that are sections of the run rather than cases (not counted
    as cases, shown first, without a pass/fail badge)."""

    title: str = "MASV verification report"
    verdict: tuple | None = None
    summary_line: str | None = None
    summaries: tuple = ()


_ENV = jinja2.Environment(loader=jinja2.PackageLoader("verification.report", "templates"),
                          autoescape=True, undefined=jinja2.StrictUndefined, trim_blocks=False,
                          keep_trailing_newline=True)


def _kv_rows(d: dict) -> list[tuple[str, str]]:
    return [(str(k), v if isinstance(v, str) else json.dumps(json_safe(v), ensure_ascii=False))
            for k, v in (d or {}).items()]


def _fig_view(f: RenderedFigure) -> dict:
    w, h = f.size
    return {"name": f.name, "check_id": f.check_id, "width": w, "height": h, "caption": f.caption,
            "b64": base64.b64encode(f.png).decode("ascii")}


def figure_view(name: str, png: bytes, caption: str, check_id: str = "") -> dict:
    """What ``figure.html.j2`` shows of one PNG figure (for pages other than the verification report)."""
    return _fig_view(RenderedFigure(name, "", png, check_id, caption))


def render_page(template: str, **context) -> str:
    """``template`` (one extending ``base.html.j2``) rendered with the report's CSS and ``context``."""
    return _ENV.get_template(template).render(css=_ENV.loader.get_source(_ENV, "report.css")[0], **context)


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
    findings.sort(key=lambda f: {"critical": 0, "warning": 1, "info": 2}[f.severity])   # stable: run order within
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
        "findings": [{"severity": f.severity, "word": SEVERITY_WORDS[f.severity], "check_id": f.check_id,
                      "text": f.text} for f in findings], "groups": groups, "tables": tables,
        "general_figures": [_fig_view(f) for f in figs if not f.check_id],
    }


def render_html(results: list[CaseResult], doc: dict, figures: list[list[RenderedFigure]] | None = None,
                page: Page | None = None) -> str:
    """The page for ``results`` (``doc`` is their results.json document; ``figures`` the output
    of ``render_figures``, rendered here when not given; ``page`` its title and verdict)."""
    page = page or Page()
    if figures is None:
        figures = render_figures(results)
    views = [_case_view(i, c, f) for i, (c, f) in enumerate(zip(results, figures))]
    is_case = [c.name not in page.summaries for c in results]
    s = dict(doc["summary"])
    if not all(is_case):       # the counts of the cases alone; critical findings of every section
        s.update({k: v for k, v in summary([c for c, k in zip(results, is_case) if k]).items()
                  if k != "critical_findings"})
    vclass, vtext = page.verdict or verdict(s)
    critical = [{"case": c["name"], "case_index": c["index"], "text": f["text"], "check_id": f["check_id"]}
                for c in views for f in c["findings"] if f["severity"] == "critical"]
    failing = [{"case": case.name, "case_index": i, "cells": check_cells(chk), "note": chk.note, "passed": False}
               for i, case in enumerate(results) for chk in case.checks if not chk.passed]
    errors = [{"case": case.name, "case_index": i, "first_line": (str(case.error).splitlines() or [""])[0]}
              for i, case in enumerate(results) if case.error is not None]
    prov = dict(doc.get("provenance") or {})
    packages = prov.pop("packages", {})
    return _ENV.get_template("report.html.j2").render(
        doc=doc, s=s, title=page.title, created=doc["created"], schema=f"{doc['schema']} v{doc['version']}",
        command=doc["command"], verdict_class=vclass, verdict_text=vtext,
        summary_line=page.summary_line or summary_line(s), critical=critical, failing=failing, errors=errors,
        summaries=[v for v, k in zip(views, is_case) if not k], cases=[v for v, k in zip(views, is_case) if k],
        columns=CHECK_COLUMNS, run_settings=_kv_rows(doc.get("settings") or {}), run_provenance=_kv_rows(prov),
        packages=_kv_rows(packages), css=_ENV.loader.get_source(_ENV, "report.css")[0])
