"""The terminal table of a verification run (and ``report.txt``)."""
from __future__ import annotations

from ..checks import CaseResult
from .formatting import (CHECK_COLUMNS, case_findings, cell, check_cells, seconds, summary, summary_line,
                         total_time)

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


def text_report(results: list[CaseResult], doc: dict, page: dict | None = None) -> str:
    """``report.txt``: a header (schema, created, command) and the table with the case tables;
    with ``page`` (a command's own title and verdict) its title, and its verdict last."""
    body = format_table(results, include_tables=True)
    if page:
        body = body.rstrip("\n").rsplit("\n", 1)[0] + f"\n{page['verdict_text']}: {page['summary_line']}\n"
    title = page["title"] if page else "masv-verify report"
    return (f"{title} (schema {doc['schema']} v{doc['version']})\n"
            f"created: {doc['created']}\ncommand: {doc['command']}\n\n" + body)
