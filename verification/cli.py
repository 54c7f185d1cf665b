"""The ``masv`` command line.  Exit codes: 0 success / all checks pass, 1 a check failed or the
model is unstable, 2 bad input."""
from __future__ import annotations

import argparse
import json
import sys

import numpy as np

from masv.validation import ValidationError


def _json_default(o):
    if isinstance(o, np.ndarray):
        return o.tolist()
    if isinstance(o, (np.floating, np.integer)):
        return o.item()
    if isinstance(o, complex):
        return {"real": o.real, "imag": o.imag}
    raise TypeError(f"not JSON serialisable: {type(o).__name__}")


def dumps(obj) -> str:
    return json.dumps(obj, indent=2, default=_json_default, allow_nan=True)


def cmd_simplex(args) -> int:
    from .simplex_case import format_simplex_summary, load_simplex_config, simplex_summary
    from masv.params import rs25_reference

    actuator, load = load_simplex_config(args.config) if args.config else rs25_reference()
    s = simplex_summary(actuator, load)
    print(dumps(s) if args.json else format_simplex_summary(s))
    return 0 if s["stable"] else 1


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="masv", description="MASV thrust-vector-control model and its multibody cross-verification")
    sub = p.add_subparsers(dest="command", required=True)
    s = sub.add_parser("simplex", help="pendulum/load resonance, eigenvalues, antiresonance and margins of the simplex actuator")
    s.add_argument("--config", help="TOML with [actuator] (preset/overrides or all fields) and [load] (J_n, R, K_L, K_n, D_n)")
    s.add_argument("--json", action="store_true", help="print JSON instead of a table")
    s.set_defaults(func=cmd_simplex)
    return p


def main(argv=None) -> int:
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:       # argparse exits 2 on bad usage already
        return int(exc.code or 0)
    try:
        return args.func(args)
    except ValidationError as exc:
        print(f"masv: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
