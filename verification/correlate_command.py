"""``masv correlate``: fit chosen model parameters to a measured piston transfer function.

    masv correlate --case NAME --measured F.csv|F.uff --fit K_L_scale,bearing_stiffness [--actuator A]
                   [--f-min HZ --f-max HZ] --out DIR

Everything the user gives is checked before the model is built (exit 2 naming the option or the
file's field): ``--fit`` names (:data:`verification.correlate.PARAMETERS`), the measured file
(:func:`verification.correlate.read_measured`), ``--actuator``, the band, ``--out``.  The report
(``verification.report.write_report``: one self-contained HTML page, figures embedded, and the
JSON) holds the fitted values with their 95 % intervals, how the bearing was modelled
(:attr:`verification.correlate.Fit.bearing_model`: the gimbal block node, or the quasi-static form
where the node does not hold in MASV), the residual and the overlay of measured,
nominal and fitted transfer functions with the residual.
"""
from __future__ import annotations

import sys

import numpy as np

from masv.validation import ValidationError


def add_parser(sub, case_args) -> None:
    s = sub.add_parser("correlate", help="fit model parameters to a measured x_a/i_c transfer function (CSV or UFF 58)")
    case_args(s)
    s.add_argument("--measured", required=True, help="CSV (freq_hz + magnitude/phase_deg or real/imag) or .uff/.unv")
    s.add_argument("--fit", required=True, help="comma-separated: K_L_scale, bearing_stiffness, gimbal_damping")
    s.add_argument("--actuator", help="actuator of the measurement (default: the first)")
    s.add_argument("--f-min", type=float, default=None, help="lowest frequency used, Hz (default: all)")
    s.add_argument("--f-max", type=float, default=None, help="highest frequency used, Hz (default: all)")
    s.add_argument("--out", required=True, help="report directory")
    s.add_argument("--force", action="store_true", help="merge into a directory this tool did not write")
    s.set_defaults(func=cmd_correlate)


def cmd_correlate(args) -> int:
    from . import correlate as C
    from .checks import CaseResult
    from .cli import _cases, _formulations, _progress
    from .report import preflight, write_report

    names = C.parse_fit(args.fit)
    meas = C.read_measured(args.measured)
    lo = -np.inf if args.f_min is None else float(args.f_min)
    hi = np.inf if args.f_max is None else float(args.f_max)
    keep = (meas.freq_hz >= lo) & (meas.freq_hz <= hi)
    if keep.sum() < len(names) + 3:
        raise ValidationError("--f-min/--f-max", f"{int(keep.sum())} measured frequencies in the band; need at least "
                                                 f"{len(names) + 3} for {len(names)} parameters")
    meas = C.Measured(meas.freq_hz[keep], meas.H[keep], meas.source)
    cases = _cases(args)
    if len(cases) != 1:
        raise ValidationError("--case", "this command takes one case")
    case = cases[0]
    acts = case.hardware.actuator_names
    act = args.actuator or acts[0]
    if act not in acts:
        raise ValidationError("--actuator", f"unknown actuator {act!r}; actuators: {list(acts)}")
    preflight(args.out, None, args.force)
    say = _progress(args)
    f = _formulations(case, args.quick, say)
    say(f"fitting {', '.join(names)} to {meas.freq_hz.size} frequencies of {meas.source}")
    nominal = C.model_response(f.modal, f.hardware, f.settings, act, meas.freq_hz, {})
    res = C.fit(f.modal, f.hardware, f.settings, act, meas, names)
    out = CaseResult(case.name, f"correlation of {act} with {meas.source}")
    out.tables["fitted parameters (95 % intervals from the Jacobian)"] = {
        "columns": ["parameter", "value", "95 % low", "95 % high"],
        "rows": [[n, res.values[n], res.ci95[n][0], res.ci95[n][1]] for n in names]}
    with np.errstate(divide="ignore"):
        rms_nom = float(np.sqrt(np.mean(np.abs((nominal - meas.H) / meas.H) ** 2) / 2))
    out.tables["bearing model"] = {"columns": ["model", "why"], "rows": [[res.bearing_model or "none", _why(res.bearing_model)]]}
    out.tables["residual"] = {"columns": ["model", "RMS relative complex error"],
                              "rows": [["nominal", rms_nom], ["fitted", res.rms_residual]]}
    out.add_figure("correlation", C.figure(meas, nominal, res, f"{case.name}: {act}"), "correlation")
    out.settings.update({"measured": str(meas.source), "fit": list(names), "actuator": act, "n_frequencies": res.n})
    command = "masv " + " ".join(sys.argv[1:]) if getattr(args, "argv", None) is None else "masv " + " ".join(args.argv)
    path = write_report([out], args.out, command=command, settings={"quick": args.quick, "cases": [case.name]},
                        force=args.force, progress=say)
    for n in names:
        print(f"{n}: {res.values[n]:.6g}  (95 %: {res.ci95[n][0]:.6g} .. {res.ci95[n][1]:.6g})")
    print(f"bearing model: {res.bearing_model or 'none'} ({_why(res.bearing_model)})")
    print(f"RMS relative error: nominal {rms_nom:.4g}, fitted {res.rms_residual:.4g}")
    print(f"report: {path / 'report.html'}")
    return 0


def _why(form) -> str:
    from . import correlate as C

    if form == C.NODE:
        return "Exudyn's topology: actuators and a fitted gimbal damper on the block, K_n/D_n on the engine"
    if form == C.QUASI_STATIC:
        return ("undamped case with the block mode static: a damper on it would be lost in MASV, so the "
                "bearing is a stroke flexibility and a fitted gimbal damper acts on the engine")
    return "no bearing fitted or in the hardware"
