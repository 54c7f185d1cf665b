"""What every ``masv`` command shares around its work: reading the command line, checking paths and
addresses before the work, and owning the files it writes.

The command line
    :func:`parse` reads ``argv`` with the parser of :func:`verification.cli.build_parser`: a
    misspelt subcommand gets "did you mean" (difflib), an unknown option is reported with the
    usage of the subcommand it was given to (not the top-level usage), a value option given twice
    is refused (:func:`refuse_repeated`; options meant to repeat use ``action="append"``), and a
    negative number written with an exponent (``--amplitudes -5e-5``) is read as the option's
    value, not as an unknown option.

Paths, before any work (exit 2, naming the option)
    :func:`check_output_file` (a file output: not a directory, its folder creatable and writable,
    not one of the command's inputs, not a file of the user's: :func:`png_is_ours`),
    :func:`check_input_file`, and the report-directory rules of :mod:`verification.report.publish`
    for directory outputs (:func:`verification.report.publish.publish_tree`).

Addresses
    :func:`check_scheduler`: a Dask scheduler address ``tcp://host:port`` (or ``tls://``), and a
    scheduler that answers there within :data:`SCHEDULER_TIMEOUT_S`.

Library code: no printing.
"""
from __future__ import annotations

import argparse
import difflib
import os
import re
import socket
import time
from pathlib import Path

from masv.validation import ValidationError

#: The "Software" text of every PNG file masv writes outside a report directory: a later run may
#: replace a PNG that carries it, never another file.
PNG_SOFTWARE = "masv-xverify"
#: Seconds allowed for a Dask scheduler to accept a connection before the run is refused.
SCHEDULER_TIMEOUT_S = 3.0


# -- the command line --------------------------------------------------------------------------

def did_you_mean(name: str, choices) -> str:
    """``"; did you mean 'x'?"`` for the closest of ``choices`` (difflib), else ``""``."""
    close = difflib.get_close_matches(str(name), [str(c) for c in choices], n=1, cutoff=0.6)
    return f"; did you mean {close[0]!r}?" if close else ""


class _Once:
    """Mixed into a store action: a second occurrence of the option is refused."""

    def __call__(self, parser, namespace, values, option_string=None):
        given = namespace.__dict__.setdefault("_masv_given", set())
        if self.dest in given:
            parser.error(f"argument {option_string}: given more than once; this option takes one value "
                         "(the command would otherwise silently use only the last)")
        given.add(self.dest)
        super().__call__(parser, namespace, values, option_string)


def subparsers(parser: argparse.ArgumentParser) -> dict:
    """``{name: subparser}`` of ``parser``'s subcommands."""
    for a in parser._actions:                       # argparse keeps them here; no public accessor
        if isinstance(a, argparse._SubParsersAction):
            return dict(a.choices)
    return {}


def refuse_repeated(parser: argparse.ArgumentParser) -> None:
    """Make every single-value option of every subcommand refuse a second occurrence."""
    for sp in [parser, *subparsers(parser).values()]:
        for a in sp._actions:
            if type(a) is argparse._StoreAction and a.option_strings:
                a.__class__ = type("Once" + type(a).__name__, (_Once, type(a)), {})


def _value_options(parser) -> set:
    out = set()
    for sp in [parser, *subparsers(parser).values()]:
        for a in sp._actions:
            if a.option_strings and a.nargs != 0:
                out.update(s for s in a.option_strings if s.startswith("--"))
    return out


_NEGATIVE = re.compile(r"^-(\d|\.\d)")


def join_negative_values(argv: list, options) -> list:
    """``--opt -5e-5`` becomes ``--opt=-5e-5`` for an option that takes a value (argparse reads
    only plain negative numbers as values, not ``-5e-5`` or ``-1,2``)."""
    out, i = [], 0
    while i < len(argv):
        a = argv[i]
        if a in options and i + 1 < len(argv) and _NEGATIVE.match(str(argv[i + 1])):
            out.append(f"{a}={argv[i + 1]}")
            i += 2
            continue
        out.append(a)
        i += 1
    return out


def parse(parser: argparse.ArgumentParser, argv) -> argparse.Namespace:
    """``parser.parse_args(argv)`` with the rules of the module docstring (argparse's exit 2 on
    bad usage, via ``SystemExit``)."""
    import sys

    argv = list(sys.argv[1:] if argv is None else argv)
    argv = join_negative_values(argv, _value_options(parser))
    subs = subparsers(parser)
    first = next((a for a in argv if not a.startswith("-")), None)
    if first is not None and first not in subs and not any(a in ("-h", "--help") for a in argv[:argv.index(first)]):
        parser.error(f"unknown command {first!r}{did_you_mean(first, subs)} (commands: {', '.join(subs)})")
    args, extra = parser.parse_known_args(argv)
    if extra:
        sp = subs.get(getattr(args, "command", None), parser)
        known = [s for a in sp._actions for s in a.option_strings]
        hint = did_you_mean(extra[0], known) if extra[0].startswith("-") else ""
        sp.error(f"unrecognized arguments: {' '.join(extra)}{hint}")
    args.__dict__.pop("_masv_given", None)
    return args


# -- paths ---------------------------------------------------------------------------------------

def _existing_ancestor(p: Path) -> Path:
    p = p.absolute()
    while not os.path.lexists(p) and p != p.parent:
        p = p.parent
    return p


def check_creatable(path, option: str) -> None:
    """``path`` can be created: the nearest existing folder above it is a writable directory."""
    path = Path(path)
    anc = _existing_ancestor(path.parent)
    if not anc.is_dir():
        raise ValidationError(option, f"cannot create {path}: {anc} is a file, not a directory")
    if not os.access(anc, os.W_OK | os.X_OK):
        raise ValidationError(option, f"cannot write {path}: the folder {anc} is not writable")


def same_file(a, b) -> bool:
    """Whether paths ``a`` and ``b`` name the same file (also through links), or one holds the other."""
    pa, pb = Path(a).absolute().resolve(), Path(b).absolute().resolve()
    if pa == pb:
        return True
    try:
        return os.path.samefile(pa, pb)
    except OSError:
        return False


def check_not_an_input(path, option: str, inputs) -> None:
    """``path`` (an output) is none of the command's ``inputs`` ({option: path}) nor a folder
    holding one of them."""
    out = Path(path).absolute().resolve()
    for name, p in inputs.items():
        if p is None:
            continue
        q = Path(p).absolute().resolve()
        if same_file(out, q) or out in q.parents:
            raise ValidationError(option, f"{path} would replace the input {name} {p}; choose another output path")


def png_is_ours(path) -> bool:
    """Whether the file ``path`` is a PNG written by masv (its "Software" text is :data:`PNG_SOFTWARE`)."""
    try:
        with open(path, "rb") as f:
            head = f.read(1 << 16)
    except OSError:
        return False
    return head.startswith(b"\x89PNG\r\n\x1a\n") and b"tEXtSoftware\x00" + PNG_SOFTWARE.encode() in head


def png_metadata() -> dict:
    """``savefig(..., metadata=png_metadata())``: the mark :func:`png_is_ours` reads."""
    return {"Software": PNG_SOFTWARE}


def check_output_file(path, option: str, inputs=None, *, suffix: str | None = None, ours=png_is_ours) -> None:
    """A file output before any work: a file name (not a directory, not under a file), in a folder
    that exists or can be created and is writable, not one of ``inputs``, and either new or a file
    ``ours`` says masv wrote (a user's file is never replaced)."""
    p = Path(path)
    if str(path).strip() == "":
        raise ValidationError(option, "expected a file name, got an empty string")
    if str(path).endswith(os.sep) or p.is_dir():
        raise ValidationError(option, f"{path} is a directory; expected a file name (e.g. {p / ('out' + (suffix or ''))})")
    if suffix and p.suffix.lower() != suffix:
        raise ValidationError(option, f"expected a {suffix} file name, got {path!r}")
    check_creatable(p.absolute(), option)
    check_not_an_input(p, option, inputs or {})
    if os.path.lexists(p):
        if not p.is_file() or p.is_symlink():
            raise ValidationError(option, f"{path} exists and is not a regular file")
        if not ours(p):
            raise ValidationError(option, f"{path} exists and was not written by masv; refusing to replace it "
                                          "(move it away or choose another file name)")
        if not os.access(p, os.W_OK) and not os.access(p.parent, os.W_OK):
            raise ValidationError(option, f"cannot replace {path}: not writable")


def check_input_file(path, option: str) -> None:
    """An input file exists and is a readable regular file."""
    p = Path(path)
    if not p.exists():
        raise ValidationError(option, f"file not found: {path}")
    if p.is_dir():
        raise ValidationError(option, f"{path} is a directory; expected a file")
    if not os.access(p, os.R_OK):
        raise ValidationError(option, f"cannot read {path}: permission denied")


def check_output_pngs(out_dir, prefix: str, option: str = "--out") -> None:
    """A directory that PNG files named ``<prefix>*.png`` will be written into: a directory (or
    creatable), writable, and every existing ``<prefix>*.png`` in it written by masv."""
    d = Path(out_dir)
    if os.path.lexists(d) and not d.is_dir():
        raise ValidationError(option, f"{out_dir} exists and is not a directory; expected a directory")
    if d.is_dir():
        if not os.access(d, os.W_OK | os.X_OK):
            raise ValidationError(option, f"cannot write into {out_dir}: the folder is not writable")
        for f in sorted(d.glob(f"{glob_escape(prefix)}*.png")):
            if not png_is_ours(f):
                raise ValidationError(option, f"{f} exists and was not written by masv; refusing to replace it "
                                              "(move it away or choose another --out)")
    else:
        check_creatable(d.absolute(), option)


def glob_escape(s: str) -> str:
    import glob
    return glob.escape(s)


# -- Dask scheduler ------------------------------------------------------------------------------

def check_scheduler(address: str, option: str = "--scheduler", timeout_s: float = SCHEDULER_TIMEOUT_S) -> None:
    """A Dask scheduler address ``tcp://host:port`` (or ``tls://``) with a scheduler that accepts a
    connection within ``timeout_s``; raises :class:`ValidationError` naming ``option``."""
    from urllib.parse import urlsplit

    want = "expected a Dask scheduler address like tcp://host:8786"
    scheme, sep, rest = str(address).partition("://")
    if not sep:
        raise ValidationError(option, f"{want}, got {address!r}")
    if scheme in ("http", "https"):
        raise ValidationError(option, f"{address!r} is a web address (the Dask dashboard is served over http, by "
                                      f"default on port 8787); {want} (the scheduler's own port, 8786 by default)")
    if scheme not in ("tcp", "tls"):
        raise ValidationError(option, f"unknown address scheme {scheme!r} in {address!r}; {want} (or tls://)")
    parts = urlsplit("//" + rest)
    try:
        port = parts.port
    except ValueError:
        raise ValidationError(option, f"the port of {address!r} is not a number from 1 to 65535; {want}") from None
    if not parts.hostname:
        raise ValidationError(option, f"no host in {address!r}; {want}")
    if port is None or port == 0:
        raise ValidationError(option, f"no port in {address!r} (a Dask scheduler listens on 8786 by default); {want}")
    if parts.path not in ("", "/") or parts.query or parts.fragment:
        raise ValidationError(option, f"{address!r} has a path or query; {want}")
    t0 = time.perf_counter()
    try:
        with socket.create_connection((parts.hostname, port), timeout=timeout_s):
            pass
    except OSError as exc:
        why = "no answer" if isinstance(exc, TimeoutError) else (exc.strerror or type(exc).__name__)
        raise ValidationError(option, f"no Dask scheduler answers at {address} ({why} after "
                                      f"{time.perf_counter() - t0:.1f} s; limit {timeout_s:g} s): start one "
                                      "(`dask scheduler`) or leave --scheduler out for a local cluster") from None
