"""Reports of a verification run (SPEC Section 8): terminal table, JSON, HTML page, report directory.

Every check reports the quantity, both values with their formulations, the error, the tolerance
and pass/fail, in a report a person can read and in JSON.  By concern:

- ``formatting``: how numbers, checks, findings and the verdict read;
- ``text_report``: ``format_table`` (terminal) and ``report.txt``;
- ``results_json``: the "masv-verify" v2 document (``results_to_json``), the one JSON sanitiser
  (``json_safe``, ``dumps``) and ``validate_results_json`` (shipped JSON Schema + consistency);
- ``provenance``: package versions, project version, source revision;
- ``html_report``: the self-contained page (jinja2 templates in ``templates/``);
- ``publish``: all file writing (``write_report``, ``preflight``, the atomic publication).
"""
from .formatting import figure_files, summary, verdict
from .html_report import FIGURE_DPI, Page, render_figures, render_html
from .provenance import run_provenance
from .publish import MARKER, cleanup_temporaries, inspect_out, preflight, write_report
from .results_json import (SCHEMA_NAME, SCHEMA_VERSION, document_text, dumps, json_safe, load_schema,
                           results_to_json, validate_results_json)
from .text_report import format_summary, format_table, text_report

__all__ = ["SCHEMA_NAME", "SCHEMA_VERSION", "FIGURE_DPI", "MARKER", "format_summary", "format_table", "text_report",
           "results_to_json", "validate_results_json", "load_schema", "write_report", "preflight",
           "inspect_out", "cleanup_temporaries", "json_safe", "dumps", "document_text", "figure_files",
           "summary", "verdict", "Page", "render_figures", "render_html", "run_provenance"]
