"""``masv correlate``: fit chosen model parameters to a measured piston transfer function.

    masv correlate --case NAME --measured F.csv|F.uff --fit K_L_scale[,...] [--actuator A]
                   [--f-min HZ --f-max HZ] --out DIR [--force]

A FEM case fits ``K_L_scale``, ``bearing_stiffness``, ``gimbal_damping``; a simplex case
(``rs25-simplex``) ``K_L`` or ``K_L_scale``, ``J_n``, ``gimbal_damping``
(:mod:`verification.correlate`).

Everything the user gives is checked before any model is built (exit 2 naming the option or the
file's column): one case, ``--fit`` names of that case's kind, ``--actuator``, the band (finite,
positive, increasing), the measured file and its units (:mod:`verification.measured`), ``--out``
and, with ``--force``, every report file it would write (a file of the user's of the same name is
refused now, not after the fit).  With the nominal model built, a magnitude column that is dB is
refused, before the fit (:func:`verification.correlate_quality.check_units`).

The report is titled as a correlation, with the fit's own verdict (RMS residual against the
noise, parameters determined and inside their ranges, not worse than nominal:
:func:`verification.correlate_quality.assess`), the fitted values with units and 95 % intervals,
how the bearing was modelled, warnings, and the overlay of measured, nominal and fitted transfer
functions.  Exit 0: the fit is within the noise (warnings possible); 1: it is not (a systematic
misfit, a parameter undetermined or at a bound, worse than nominal); 2: bad input; 3: internal error.
"""
from __future__ import annotations

import dataclasses
import math
import sys
from dataclasses import dataclass

import numpy as np

from masv.validation import ValidationError

#: The fewest frequencies in the band: the noise estimate needs 5, each parameter one more.
MIN_FREQUENCIES = 5
TITLE = "MASV correlation report"


def add_parser(sub, case_args) -> None:
    s = sub.add_parser("correlate", help="fit model parameters to a measured x_a/i_c transfer function (CSV or UFF 58)")
    case_args(s)
    s.add_argument("--measured", required=True,
                   help="CSV (freq_hz with magnitude [m/A or a stated unit] or magnitude_db, and phase_deg or "
                        "phase_rad; or real and imag) or UFF type 58 (.uff/.unv)")
    s.add_argument("--fit", required=True,
                   help="comma-separated; FEM cases: K_L_scale, bearing_stiffness, gimbal_damping; simplex cases: "
                        "K_L (or K_L_scale), J_n, gimbal_damping")
    s.add_argument("--actuator", help="actuator of the measurement (default: the first)")
    s.add_argument("--f-min", type=float, default=None, help="lowest frequency used, Hz (default: all)")
    s.add_argument("--f-max", type=float, default=None, help="highest frequency used, Hz (default: all)")
    s.add_argument("--out", required=True, help="report directory")
    s.add_argument("--force", action="store_true", help="merge into a directory this tool did not write")
    s.set_defaults(func=cmd_correlate)


@dataclass(frozen=True)
class Plan:
    """A checked command line: the case, the fitted names, the actuator and the band's data."""

    case: object
    names: tuple
    actuator: str
    meas: object


def _band(args) -> tuple[float, float]:
    out = []
    for opt, v, default in (("--f-min", args.f_min, 0.0), ("--f-max", args.f_max, math.inf)):
        if v is None:
            out.append(default)
            continue
        if not math.isfinite(v) or v <= 0:
            raise ValidationError(opt, f"expected a finite frequency above 0 Hz, got {v!r}")
        out.append(float(v))
    if not out[1] > out[0]:
        raise ValidationError("--f-max", f"expected a frequency above --f-min = {out[0]:g} Hz, got {out[1]:g}")
    return out[0], out[1]


def check(args) -> Plan:
    """Every option and the measured file, before any model is built (module docstring)."""
    from . import correlate as C
    from .cli import _cases
    from .preflight import MAX_FREQUENCIES, single_case

    single_case(args)
    case = _cases(args)[0]
    if case.kind == "simplex":
        params, actuators = C.simplex_parameters(case.simplex[1]), ("A1",)
    elif case.kind == "fem":
        params, actuators = C.FEM_PARAMETERS, tuple(case.hardware.actuator_names)
    else:
        raise ValidationError("--case", f"case {case.name!r} is a {case.kind!r} case; correlate needs a FEM or simplex case")
    names = C.parse_fit(args.fit, params)
    act = args.actuator or actuators[0]
    if act not in actuators:
        raise ValidationError("--actuator", f"unknown actuator {act!r}; actuators of {case.name}: {list(actuators)}")
    lo, hi = _band(args)
    meas = C.read_measured(args.measured)
    keep = (meas.freq_hz >= lo) & (meas.freq_hz <= hi)
    need = max(MIN_FREQUENCIES, len(names) + 3)
    if keep.sum() > MAX_FREQUENCIES:
        raise ValidationError("--measured", f"{int(keep.sum()):,} frequencies in the band; expected at most "
                                            f"{MAX_FREQUENCIES:,} (each model evaluation of the fit takes them all): "
                                            "thin the data or narrow --f-min/--f-max")
    if keep.sum() < need:
        raise ValidationError("--f-min/--f-max", f"{int(keep.sum())} measured frequencies in {lo:g} .. {hi:g} Hz (the "
                                                 f"file has {meas.freq_hz[0]:.4g} .. {meas.freq_hz[-1]:.4g} Hz); need at "
                                                 f"least {need} for {len(names)} parameter(s)")
    meas = dataclasses.replace(meas, freq_hz=meas.freq_hz[keep], H=meas.H[keep],
                               raw={k: v[keep] for k, v in meas.raw.items() if np.shape(v) == keep.shape})
    _check_out(args, case.name)
    return Plan(case, names, act, meas)


def _check_out(args, case_name: str) -> None:
    """``--out`` as ``verify`` checks it, and with ``--force`` every file the report will write."""
    from pathlib import Path

    from .report import inspect_out, preflight
    from .report.formatting import slug
    from .report.publish import REPORT_FILES, _check_merge

    preflight(args.out, None, args.force)
    out = Path(args.out).absolute()
    if inspect_out(out, args.force) == "merge":
        _check_merge(out, dict.fromkeys([*REPORT_FILES, f"{slug(case_name)}/correlation.png"], b""))


def cmd_correlate(args) -> int:
    from . import correlate as C
    from . import correlate_quality as Q
    from .cli import _formulations, _progress
    from .report import Page, write_report

    plan = check(args)
    case, names, act, meas = plan.case, plan.names, plan.actuator, plan.meas
    say = _progress(args)
    if case.kind == "simplex":
        target, bearing = C.simplex_target(*case.simplex), False
    else:
        f = _formulations(case, args.quick, say)
        from .formulations import eigenmode_modal
        target, bearing = C.fem_target(eigenmode_modal(f), f.hardware, f.settings, act), True
    nominal = target.response(meas.freq_hz, {})
    Q.check_units(meas, nominal)
    warnings = Q.unit_findings(meas, nominal)
    say(f"fitting {', '.join(names)} to {meas.freq_hz.size} frequencies of {meas.source}")
    res = C.fit_target(target, meas, names)
    verdict = Q.assess(res, target, meas.notes)
    out = _result(case, act, meas, names, target, res, nominal, verdict, warnings, bearing)
    page = Page(title=TITLE, verdict=(verdict.verdict_class, verdict.verdict_text), summary_line=verdict.summary_line)
    command = "masv " + " ".join(sys.argv[1:] if getattr(args, "argv", None) is None else args.argv)
    path = write_report([out], args.out, command=command, settings={"quick": args.quick, "cases": [case.name]},
                        force=args.force, progress=say, page=page)
    _print(res, target, verdict, out.findings, bearing)
    print(f"report: {path / 'report.html'}")
    return 0 if verdict.passed else 1


def _result(case, act, meas, names, target, res, nominal, verdict, warnings, bearing):
    from . import correlate as C
    from .checks import CaseResult

    out = CaseResult(case.name, f"correlation of {act} with {meas.source}")
    out.checks.extend(verdict.checks)
    out.findings.extend(warnings + verdict.findings)
    out.tables["fit quality"] = {
        "columns": ["verdict", "RMS residual, fitted", "RMS residual, nominal", "noise estimate", "frequencies",
                    "band, Hz"],
        "rows": [[verdict.verdict_text, res.rms_residual, res.rms_nominal, res.noise_rms, res.n,
                  f"{meas.freq_hz[0]:.4g} .. {meas.freq_hz[-1]:.4g}"]]}
    out.tables["fitted parameters (95 % intervals from the Jacobian)"] = {
        "columns": ["parameter", "unit", "nominal", "value", "95 % low", "95 % high", "meaning"],
        "rows": [[n, res.units[n], _nominal(target, n), res.values[n], res.ci95[n][0], res.ci95[n][1],
                  target.parameters[n].meaning] for n in names]}
    if bearing:
        out.tables["bearing model"] = {"columns": ["model", "why"],
                                       "rows": [[res.bearing_model or "none", _why(res.bearing_model)]]}
    out.add_figure("correlation", C.figure(meas, nominal, res, f"{case.name}: {act}"), "FIT")
    out.settings.update({"measured": str(meas.source), "measured_form": meas.form,
                         "measured_columns": {k: list(v) for k, v in meas.columns.items()}, "fit": list(names),
                         "actuator": act, "n_frequencies": res.n, "verdict": verdict.verdict_text,
                         "units": {n: res.units[n] for n in names}})
    return out


def _nominal(target, name: str):
    """The parameter's value in the nominal model ("none" where the nominal model has no such element)."""
    if name == "K_L_scale":
        return 1.0
    if target.kind == "simplex" and name in ("K_L", "J_n"):
        return target.parameters[name].start
    if name == "gimbal_damping":
        return 0.0                      # the fitted damper is added to the case's own
    return "rigid (none)"


def _print(res, target, verdict, findings, bearing: bool) -> None:
    for n in res.names:
        unit = res.units[n]
        lo, hi = res.ci95[n]
        ci = f"(95 %: {lo:.6g} .. {hi:.6g})" if np.isfinite(lo) else "(undetermined)"
        print(f"{n}: {res.values[n]:.6g}{'' if unit == '1' else ' ' + unit}  {ci}")
    if bearing:
        print(f"bearing model: {res.bearing_model or 'none'} ({_why(res.bearing_model)})")
    print(f"RMS relative error: nominal {res.rms_nominal:.4g}, fitted {res.rms_residual:.4g}, "
          f"noise estimate {res.noise_rms:.4g} ({res.n} frequencies)")
    for f in sorted(findings, key=lambda f: f.severity == "info"):
        print(f"{'note' if f.severity == 'info' else f.severity.upper()}: {f.text}")
    print(f"{verdict.verdict_text}: {verdict.summary_line}")


def _why(form) -> str:
    from . import correlate as C

    if form == C.NODE:
        return "Exudyn's topology: actuators and a fitted gimbal damper on the block, K_n/D_n on the engine"
    if form == C.QUASI_STATIC:
        return ("undamped case with the block mode static: a damper on it would be lost in MASV, so the "
                "bearing is a stroke flexibility and a fitted gimbal damper acts on the engine")
    return "no bearing fitted or in the hardware"
