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
import glob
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
    first = next((a for a in argv if not a.startswith("-")), None)     # the top level has no value options
    if first is not None and first not in subs:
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
        for f in sorted(d.glob(f"{glob.escape(prefix)}*.png")):
            if not png_is_ours(f):
                raise ValidationError(option, f"{f} exists and was not written by masv; refusing to replace it "
                                              "(move it away or choose another --out)")
    else:
        check_creatable(d.absolute(), option)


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


# -- the paths and sizes of each command, in the one validation pass ------------------------------

def _inputs(args) -> dict:
    """The input files of a command line, by option."""
    out = {}
    configs = getattr(args, "config", None)
    for k, c in enumerate([configs] if isinstance(configs, str) else configs or ()):
        out[f"--config[{k}]" if isinstance(configs, list) and len(configs) > 1 else "--config"] = c
    for opt in ("spec", "nonlinear", "interface", "hardware"):
        if getattr(args, opt, None):
            out[f"--{opt}"] = getattr(args, opt)
    return out


#: The files ``masv export`` writes, by format (fem_models.io.writers).
EXPORT_FILES = {"nastran": ("model.bdf", "model.op4", "interface.toml"),
                "abaqus": ("model.inp", "model_MASS1.mtx", "model_STIF1.mtx", "interface.toml")}
#: The files ``masv sweep`` writes.
SWEEP_FILES = ("sweep.parquet", "sweep.csv", "sweep.html", "sweep.json")


def check_out_dir(out, force: bool, names=(), inputs=None, option: str = "--out") -> None:
    """An output directory by the report-directory rules (:mod:`verification.report.publish`),
    before the work: with ``force`` on a directory of the user's, none of the files ``names``
    the command will write may be there already unless masv wrote it; not one of ``inputs``."""
    from .report.publish import _check_merge, preflight

    mode = preflight(out, None, force)
    if mode == "merge" and names:
        _check_merge(Path(out), dict.fromkeys(names, b""))
    check_not_an_input(out, option, inputs or {})


def check_command(args, cases) -> None:
    """Paths, sizes and addresses of the in-scope commands, after the cases are loaded and before
    any work (exit 2 naming the option).  Outputs: never a directory where a file is expected, a
    path under a file, an unwritable folder, one of the inputs, or a file of the user's."""
    from .report.publish import preflight as check_out

    cmd = args.command
    inputs = _inputs(args)
    if cmd == "verify":
        from .report.publish import REPORT_FILES
        for opt in ("out", "json"):
            if getattr(args, opt):
                check_not_an_input(getattr(args, opt), f"--{opt}", inputs)
        check_out(args.out, args.json, args.force)
        if args.out:
            check_out_dir(args.out, args.force, REPORT_FILES)
    elif cmd == "convergence" and args.out:
        check_output_file(args.out, "--out", inputs, suffix=".png")
    elif cmd == "figures":
        label = f"{cases[0].name}{'-quick' if args.quick else ''}-"
        check_output_pngs(args.out, label)
    elif cmd == "export":
        check_export(args, cases[0])
    elif cmd == "baseline":
        check_baseline_into(args)
    elif cmd == "greenrun":
        from .greenrun_command import check_amplitude_units, parse_amplitudes
        if args.nonlinear:
            check_input_file(args.nonlinear, "--nonlinear")
        check_amplitude_units(parse_amplitudes(args.amplitudes), cases)
        from .report.publish import REPORT_FILES
        check_out_dir(args.out, args.force, REPORT_FILES, inputs)


def check_baseline_into(args) -> None:
    """``baseline check --into DIR`` reads DIR (it must exist: checking against the embedded
    baselines instead would say PASS on the wrong ones); ``update``/``rekey`` write there;
    ``update`` needs ``--reason``."""
    if args.into:
        d = Path(args.into)
        if args.action == "check":
            if not d.is_dir():
                raise ValidationError("--into", f"{args.into} is not a directory of stored baselines (`masv baseline "
                                                "update --into DIR` writes one); without --into the embedded ones are used")
        elif os.path.lexists(d) and not d.is_dir():
            raise ValidationError("--into", f"{args.into} exists and is not a directory")
        elif d.is_dir():
            if not os.access(d, os.W_OK | os.X_OK):
                raise ValidationError("--into", f"cannot write into {args.into}: the folder is not writable")
        else:
            check_creatable(d.absolute(), "--into")
    reason = getattr(args, "reason", None)
    if args.action == "update" and not (reason and reason.strip()):
        raise ValidationError("--reason", "expected the reason the baseline changes (e.g. --reason \"preset K_ac "
                                          "re-measured\"); it is stored in the baseline file")
    if args.action != "update" and reason:
        raise ValidationError("--reason", f"only `masv baseline update` records a reason, not {args.action!r}")


def check_export(args, case) -> None:
    """``masv export``: a FEM case, a mesh size ``--maxh`` whose mesh stays within the FE limit,
    and an output directory by the report-directory rules."""
    import math

    from fem_models.structures import estimate_mesh

    from .preflight import MAX_FE_DOFS

    if case.kind != "fem":
        raise ValidationError("--case", f"case {case.name!r} has no FE model (kind {case.kind!r}); expected a FEM case")
    if args.maxh is not None:
        if not (math.isfinite(args.maxh) and args.maxh > 0):
            raise ValidationError("--maxh", f"expected a finite positive mesh size in m, got {args.maxh!r}")
        if case.hardware.structure.imported:
            raise ValidationError("--maxh", "the case's structure is an imported model: it has no mesh size to set")
        est = estimate_mesh(case.hardware, args.maxh)
        if est.n_dofs > MAX_FE_DOFS:
            lo = _smallest_maxh(case.hardware, args.maxh)
            want = f"expected --maxh >= {lo:.3g} m for this structure" if lo else "expected a larger --maxh"
            raise ValidationError("--maxh", f"a mesh size of {args.maxh:g} m gives about {est.n_dofs:,} FE degrees of "
                                            f"freedom and {est.bytes / 1e9:,.1f} GB (estimated without meshing, good to "
                                            f"a factor 1.5); the limit is {MAX_FE_DOFS:,} DoF: {want}")
    check_out_dir(args.out, args.force, EXPORT_FILES[args.format])


def _smallest_maxh(hw, maxh: float) -> float | None:
    """About the smallest mesh size within the FE limit (bisection on the estimate, in log), or
    None when no mesh size up to 10^4 times ``maxh`` is (the parts' thickness bounds the element)."""
    import math

    from fem_models.structures import estimate_mesh

    from .preflight import MAX_FE_DOFS

    lo, hi = math.log(maxh), math.log(max(maxh, 1e-3) * 1e4)
    if estimate_mesh(hw, math.exp(hi)).n_dofs > MAX_FE_DOFS:
        return None
    for _ in range(30):
        mid = 0.5 * (lo + hi)
        lo, hi = (lo, mid) if estimate_mesh(hw, math.exp(mid)).n_dofs <= MAX_FE_DOFS else (mid, hi)
    return math.exp(hi)
