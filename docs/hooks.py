"""MkDocs hook: pages generated from the code at build time, so that they cannot drift from it.

* ``<!-- masv:cli -->`` becomes the command-line reference, read from the argparse parser of
  :func:`verification.cli.build_parser` (every subcommand, its usage, and each argument with its
  default, choices and help text).
* ``<!-- masv:tolerances -->`` becomes the table of every tolerance in
  :mod:`verification.tolerances`, with the ``#:`` comment that states where the value comes from.
* ``<!-- masv:analysis -->`` becomes the table of a case's ``[analysis]`` settings: the fields of
  :class:`verification.cases.Analysis`, their defaults and the comments beside them.
"""
from __future__ import annotations

import argparse
import ast
import re
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
CLI_MARK = "<!-- masv:cli -->"
TOL_MARK = "<!-- masv:tolerances -->"
ANALYSIS_MARK = "<!-- masv:analysis -->"


def _cell(text) -> str:
    """Text for one markdown table cell."""
    return " ".join(str(text).split()).replace("|", "\\|")


def _help(action: argparse.Action) -> str:
    text = action.help or ""
    if "%" in text:
        params = {k: v for k, v in vars(action).items() if v is not argparse.SUPPRESS}
        params["default"] = action.default
        try:
            text = text % params
        except (KeyError, TypeError, ValueError):
            text = text.replace("%%", "%")
    return text


def _argument_row(action: argparse.Action) -> str:
    if action.option_strings:
        name = ", ".join(f"`{o}`" for o in action.option_strings)
        if action.nargs != 0:
            name += f" `{action.metavar or action.dest.upper()}`"
    else:
        name = f"`{action.metavar or action.dest}`"
    facts = []
    if action.choices:
        facts.append("one of " + ", ".join(f"`{c}`" for c in action.choices))
    if action.required and action.option_strings:
        facts.append("required")
    if action.default not in (None, False, argparse.SUPPRESS) and action.option_strings:
        facts.append(f"default `{action.default}`")
    return f"| {name} | {_cell(_help(action))} | {_cell('; '.join(facts))} |"


def _subcommands(parser: argparse.ArgumentParser):
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            helps = {a.dest: a.help for a in action._choices_actions}
            for name, sub in action.choices.items():
                yield name, helps.get(name, ""), sub


def cli_reference() -> str:
    """The markdown of the command-line reference, from :func:`verification.cli.build_parser`."""
    if str(ROOT) not in sys.path:
        sys.path.insert(0, str(ROOT))
    from verification.cli import build_parser

    parser = build_parser()
    subs = list(_subcommands(parser))
    out = [f"`masv`: {parser.description}.", "", "| command | what it does |", "|---|---|"]
    out += [f"| [`masv {name}`](#masv-{name}) | {_cell(hlp)} |" for name, hlp, _ in subs]
    for name, hlp, sub in subs:
        out += ["", f"## masv {name}", "", _cell(hlp[:1].upper() + hlp[1:]) + ".", "",
                "```text", sub.format_usage().strip(), "```", ""]
        rows = [a for a in sub._actions if not isinstance(a, argparse._HelpAction)]
        if rows:
            out += ["| argument | meaning | notes |", "|---|---|---|"] + [_argument_row(a) for a in rows]
    return "\n".join(out) + "\n"


def tolerance_table() -> str:
    """Every ``NAME = value`` of verification/tolerances.py with the ``#:`` comment above it."""
    path = ROOT / "verification" / "tolerances.py"
    lines = path.read_text(encoding="utf-8").splitlines()
    rows = ["| name | value | where it comes from |", "|---|---|---|"]
    for node in ast.parse("\n".join(lines)).body:
        if not (isinstance(node, ast.Assign) and len(node.targets) == 1 and isinstance(node.targets[0], ast.Name)):
            continue
        name = node.targets[0].id
        if not re.match(r"^(V\d+|RIGID|REQUIRED)", name):
            continue
        comment, k = [], node.lineno - 2
        while k >= 0 and lines[k].lstrip().startswith("#:"):
            comment.insert(0, lines[k].lstrip()[2:].strip())
            k -= 1
        value = ast.get_source_segment("\n".join(lines), node.value)
        if not comment:
            comment = ["(with the row above)"]
        rows.append(f"| `{name}` | `{value}` | {_cell(' '.join(comment))} |")
    return "\n".join(rows) + "\n"


def analysis_table() -> str:
    """The fields of ``verification.cases.Analysis`` with their defaults and trailing comments."""
    source = (ROOT / "verification" / "cases.py").read_text(encoding="utf-8")
    lines = source.splitlines()
    cls = next(n for n in ast.parse(source).body if isinstance(n, ast.ClassDef) and n.name == "Analysis")
    rows = ["| `[analysis]` key | default | meaning |", "|---|---|---|"]
    for node in cls.body:
        if not (isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name)):
            continue
        comment = [lines[node.lineno - 1].partition("#")[2].strip()]
        k = node.end_lineno
        while k < len(lines) and lines[k].lstrip().startswith("#") and "=" not in lines[k].partition("#")[0]:
            comment.append(lines[k].lstrip()[1:].strip())
            k += 1
        default = ast.get_source_segment(source, node.value) if node.value is not None else ""
        rows.append(f"| `{node.target.id}` | `{_cell(default)}` | {_cell(' '.join(comment))} |")
    return "\n".join(rows) + "\n"


def on_page_markdown(markdown: str, page=None, config=None, files=None, **kwargs) -> str:
    """MkDocs event: fill in the generated parts of a page."""
    if CLI_MARK in markdown:
        markdown = markdown.replace(CLI_MARK, cli_reference())
    if TOL_MARK in markdown:
        markdown = markdown.replace(TOL_MARK, tolerance_table())
    if ANALYSIS_MARK in markdown:
        markdown = markdown.replace(ANALYSIS_MARK, analysis_table())
    return markdown
