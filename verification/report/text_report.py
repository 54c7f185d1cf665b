"""The terminal output of a verification run (:func:`format_summary`; every row with
:func:`format_table`, also ``report.txt``)."""
from __future__ import annotations

import textwrap

from ..checks import CaseResult
from .formatting import (CHECK_COLUMNS, case_findings, cell, check_cells, error_text, seconds, summary,
                         summary_line, total_time)

_FINDING_PREFIX = {"info": "FINDING", "warning": "WARNING", "critical": "CRITICAL"}


def _fixed_width(rows: list[list[str]], header: list[str] | None = None, indent: str = "  ") -> list[str]:
    allrows = ([header] if header else []) + rows
    if not allrows:
        return []
    ncol = max(len(r) for r in allrows)
    allrows = [list(r) + [""] * (ncol - len(r)) for r in allrows]
    widths = [max(len(r[j]) for r in allrows) for j in range(ncol)]
    lines = []
    for i, r in enumerate(allrows):
        lines.append((indent + " | ".join(s.ljust(w) for s, w in zip(r, widths))).rstrip())
        if header and i == 0:
            lines.append(indent + "-+-".join("-" * w for w in widths))
    return lines


def format_table(results: list[CaseResult], include_tables: bool = False) -> str:
    """Fixed-width text report of ``results`` for the terminal.

    Parameters
    ----------
    results : list of CaseResult
    include_tables : bool
        Also print each case's ``tables`` (used for ``report.txt``).

    Returns
    -------
    str
        Per case a header line (name, status, total time), error and findings ("FINDING:",
        "WARNING:", "CRITICAL:" by severity), one row per check (id | quantity | reference |
        compared | error | tolerance | PASS/FAIL, notes of failing checks below), and a final
        summary line "N checks: P passed, F failed; cases: ... -> verdict".
    """
    out: list[str] = []
    for case in results:
        total = total_time(case)
        head = f"== {case.name} [{case.status.upper()}]"
        if total is not None:
            head += f"  total {seconds(total)}"
        nc = len(case.checks)
        head += f"  ({nc - sum(not c.passed for c in case.checks)}/{nc} checks passed)"
        out.append(head)
        if case.description:
            out.append(f"  {case.description}")
        if case.error is not None:
            for i, line in enumerate(str(case.error).splitlines() or [""]):
                out.append(("  ERROR: " if i == 0 else "         ") + line)
        for f in case_findings(case):
            tag = f" [{f.check_id}]" if f.check_id else ""
            out.append(f"  {_FINDING_PREFIX[f.severity]}{tag}: {f.text}")
        if case.checks:
            rows = [check_cells(c) for c in case.checks]
            lines = _fixed_width(rows, CHECK_COLUMNS)
            body = lines[:2]
            for c, line in zip(case.checks, lines[2:]):     # notes of failing checks go under their row
                body.append(line)
                if not c.passed and c.note:
                    body.append(f"      note: {c.note}")
            out.extend(body)
        elif case.error is None:
            out.append("  (no checks)")
        if include_tables:
            for tname, tab in (case.tables or {}).items():
                out.append(f"  table {tname}:")
                cols = [str(x) for x in tab.get("columns", [])]
                rows = [[cell(v) for v in row] for row in tab.get("rows", [])]
                out.extend(_fixed_width(rows, cols or None, indent="    "))
        out.append("")
    out.append(summary_line(summary(results)))
    return "\n".join(out) + "\n"


#: The terminal summary's width (columns).
SUMMARY_WIDTH = 100


def _wrapped(text: str, first: str, width: int) -> list[str]:
    return textwrap.wrap(text, width=width, initial_indent=first, subsequent_indent=" " * min(len(first), 8),
                         break_long_words=True, break_on_hyphens=False) or [first.rstrip()]


def _failure_line(c) -> str:
    ref, cmp_ = check_cells(c)[2:4]
    tol = "" if c.error_kind == "flag" else f", error {error_text(c, c.error)} > {error_text(c, c.tolerance)}"
    return f"FAIL {c.id} {c.quantity}: reference {ref}, compared {cmp_}{tol}" + (f"; {c.note}" if c.note else "")


def _worst(checks):
    """The check nearest its tolerance (largest error / tolerance) and that ratio, or (None, nan)."""
    best, ratio = None, float("nan")
    for c in checks:
        if c.error_kind == "flag" or not c.tolerance > 0 or c.error != c.error:
            continue
        r = c.error / c.tolerance
        if best is None or r > ratio:
            best, ratio = c, r
    return best, ratio


def _id_lines(case: CaseResult, width: int) -> list[str]:
    """One line per check id: passed/total and the check nearest its tolerance."""
    by_id: dict[str, list] = {}
    for c in case.checks:
        by_id.setdefault(c.id, []).append(c)
    lines = []
    for cid, cs in by_id.items():
        n_pass = sum(c.passed for c in cs)
        line = f"  {cid:5s} {'PASS' if n_pass == len(cs) else 'FAIL'} {n_pass:3d}/{len(cs):<3d}"
        w, r = _worst(cs)
        if w is not None:
            tail = f" {error_text(w, w.error)} ({100 * r:.0f} % of its tolerance)"
            room = width - len(line) - len(" nearest: ") - len(tail)
            q = w.quantity if len(w.quantity) <= room else w.quantity[:max(room - 3, 0)] + "..."
            line += f" nearest: {q}{tail}"
        lines.append(line[:width])
    return lines


def format_summary(results: list[CaseResult], width: int = SUMMARY_WIDTH) -> str:
    """The terminal summary of ``results`` within ``width`` columns: per case its header, then
    errors, failed checks, critical findings and warnings (wrapped), then one line per check id,
    the count of info findings; last the verdict line.  ``format_table`` prints every row."""
    out: list[str] = []
    for case in results:
        nc = len(case.checks)
        total = total_time(case)
        head = f"== {case.name} [{case.status.upper()}] {nc - sum(not c.passed for c in case.checks)}/{nc} checks passed"
        out.extend(_wrapped(head + (f", total {seconds(total)}" if total is not None else ""), "", width))
        if case.error is not None:
            out.extend(_wrapped(" ".join(str(case.error).split()), "  ERROR: ", width))
        for c in case.checks:
            if not c.passed:
                out.extend(_wrapped(_failure_line(c), "  ", width))
        findings = case_findings(case)
        for sev in ("critical", "warning"):
            for f in (f for f in findings if f.severity == sev):
                tag = f" [{f.check_id}]" if f.check_id else ""
                out.extend(_wrapped(f.text, f"  {_FINDING_PREFIX[sev]}{tag}: ", width))
        out.extend(_id_lines(case, width))
        n_info = sum(f.severity == "info" for f in findings)
        if n_info:
            out.append(f"  {n_info} info finding{'s' if n_info != 1 else ''} (listed in the report; --all prints them here)")
        out.append("")
    line = summary_line(summary(results))
    counts, _, verdict_text = line.rpartition(" -> ")
    out.extend([line] if len(line) <= width else _wrapped(counts, "", width) + [f"-> {verdict_text}"])
    return "\n".join(out) + "\n"


def text_report(results: list[CaseResult], doc: dict, page=None) -> str:
    """``report.txt``: a header (schema, created, command) and the table with the case tables;
    with a ``page`` (``html_report.Page``) that has a verdict of its own, its title, and its
    verdict last."""
    body = format_table(results, include_tables=True)
    own = page is not None and page.verdict is not None
    if own:
        body = body.rstrip("\n").rsplit("\n", 1)[0] + f"\n{page.verdict[1]}: {page.summary_line or ''}\n"
    title = page.title if own else "masv-verify report"
    return (f"{title} (schema {doc['schema']} v{doc['version']})\n"
            f"created: {doc['created']}\ncommand: {doc['command']}\n\n" + body)
