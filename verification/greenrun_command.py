"""``masv greenrun``: apparent load resonance against amplitude, ambient against hot fire, term by term.

    masv greenrun --case core-stage-ambient --case core-stage-hotfire [--quick]
                  [--nonlinear FILE] [--amplitudes 5e-5,2e-4,8e-4] [--actuator E1-pitch] --out DIR

The programme is :mod:`verification.greenrun`.  The nonlinear elements are the first case's
``[nonlinear]`` table, else ``--nonlinear FILE`` (a TOML file with one ``[nonlinear]`` table),
else the shipped representative set (``verification/nonlinear/green-run.toml``).  The first case
is the reference (ambient); with two cases the report has the ambient-against-hot-fire shift.

Everything is checked before any model is built (exit 2 naming the option or field), and the
number of simulations and simulated seconds are announced before they start; each simulation
reports its progress.  The report (one self-contained HTML page and the JSON) has one section per
case with the V12 checks of every term and amplitude, and a section "green run" with the
term-by-term table, the ambient-against-hot-fire shift and its parts, the explanation in words
(findings), the stepped sine's accuracy (the identified against the linearised Exudyn notch of the
amplitude-independent terms) and the notch-against-amplitude figure.

Each simulation is kept as it completes (:mod:`verification.greenrun_store`): a run interrupted
(Ctrl-C, a kill) and started again with the same command takes the simulations it finds, says so
on stderr, and simulates only the others; its report has the numbers of an uninterrupted run.
"""
from __future__ import annotations

import sys


def add_parser(sub, case_args) -> None:
    hlp = ("apparent load resonance against command amplitude, term by term (friction, deadband, bearing, "
           "thrust), Exudyn against MASV describing functions")
    s = sub.add_parser("greenrun", help=hlp, description=hlp[:1].upper() + hlp[1:] + ". " + RESUME_HELP)
    case_args(s, many=True)
    s.add_argument("--nonlinear", help="TOML file with a [nonlinear] table (default: the case's, else the shipped "
                                       "representative Green Run set)")
    s.add_argument("--amplitudes", default="5e-5,2e-4,8e-4",
                   help="comma-separated command amplitudes in A (5e-5 is 50 uA), positive, increasing, at most 8, "
                        "each at most 0.1 m of stroke at the actuator's DC gain")
    s.add_argument("--actuator", help="actuator driven (default: the first)")
    s.add_argument("--dwell", default=None, metavar="POINTS,SPAN,SETTLE,MEASURE,FIRST,STEPS",
                   help="stepped sine: dwell frequencies, their half span (fraction of the linear notch), settling "
                        "and measured cycles per dwell, settling cycles of the first dwell, time steps per period of "
                        "the highest frequency (default: 9,0.2,6,4,10,100, V12's)")
    s.add_argument("--out", required=True, help="report directory")
    s.add_argument("--force", action="store_true", help="merge into a directory this tool did not write")
    s.set_defaults(func=cmd_greenrun)


RESUME_HELP = ("Each stepped-sine simulation (a case, a term, an amplitude) is kept as it completes, in masv's cache "
               "folder ($XDG_CACHE_HOME/masv/greenruns, else ~/.cache/masv/greenruns): a run interrupted by Ctrl-C or "
               "a kill resumes when the same command is run again, which takes the kept simulations (saying so on "
               "stderr), simulates only the others and writes the report of an uninterrupted run.  Nothing is reused "
               "across a changed case, hardware, nonlinear element, amplitude, --dwell, --actuator, --quick or code "
               "version.  The folder is removed once the report is written.")


def parse_amplitudes(text: str) -> tuple:
    from masv.validation import ValidationError

    from .greenrun import check_amplitudes
    try:
        vals = [float(x) for x in str(text).split(",") if x.strip()]
    except ValueError:
        raise ValidationError("--amplitudes", f"expected comma-separated numbers in A, got {text!r}") from None
    return check_amplitudes(vals)


#: Largest stroke amplitude (m) a command amplitude may ask for at the actuator's DC gain: a TVC
#: actuator strokes a few centimetres (the reference's 10 m/A DC gain gives 0.1 m at 10 mA).
MAX_STROKE_AMPLITUDE_M = 0.1


def check_amplitude_units(amps, cases) -> None:
    """The amplitudes (A) ask for at most :data:`MAX_STROKE_AMPLITUDE_M` of stroke at each case's
    largest actuator DC gain ``k_tm / k_fb`` (m/A); values in microamps or milliamps written as
    plain numbers (``50,200,800``) are refused with the unit expected."""
    from masv.validation import ValidationError

    gains = [a.params.k_tm / a.params.k_fb for c in cases if c.kind == "fem" for a in c.hardware.actuators
             if a.params.k_fb > 0]
    if not gains:
        return
    g = max(gains)
    top = max(amps)
    if top * g > MAX_STROKE_AMPLITUDE_M:
        hint = (f" ({top:g} looks like microamps: {top:g} uA is {top * 1e-6:g} A)" if top >= 1 else "")
        raise ValidationError("--amplitudes", f"{top:g} A asks for about {top * g:.3g} m of stroke at the actuator's "
                                              f"DC gain k_tm/k_fb = {g:.3g} m/A; the amplitudes are in A{hint}: expected "
                                              f"0 < amplitude <= {MAX_STROKE_AMPLITUDE_M / g:.3g} A "
                                              f"({MAX_STROKE_AMPLITUDE_M:g} m of stroke; the default is 5e-5,2e-4,8e-4)")


def parse_dwell(text) -> dict:
    """``--dwell POINTS,SPAN,SETTLE,MEASURE,FIRST,STEPS`` (integers but SPAN), checked."""
    from masv.validation import ValidationError

    from .suite import nonlinear as V
    if text is None:
        return dict(V.DWELL)
    parts = str(text).split(",")
    keys = ("points", "span", "settle_cycles", "measure_cycles", "first_settle_cycles", "steps_per_period")
    if len(parts) != len(keys):
        raise ValidationError("--dwell", f"expected 6 comma-separated values {','.join(keys)}, got {text!r}")
    try:
        vals = {k: (float(v) if k == "span" else int(v)) for k, v in zip(keys, parts)}
    except ValueError:
        raise ValidationError("--dwell", f"expected integers (and a number for the span), got {text!r}") from None
    if not (5 <= vals["points"] <= 25 and 0.02 <= vals["span"] <= 0.5 and vals["settle_cycles"] >= 1
            and vals["measure_cycles"] >= 2 and vals["first_settle_cycles"] >= vals["settle_cycles"]
            and 20 <= vals["steps_per_period"] <= 1000):
        raise ValidationError("--dwell", "expected 5-25 points, span 0.02-0.5, settle >= 1, measure >= 2, "
                                         f"first >= settle, 20-1000 steps per period; got {text!r}")
    return vals


def cmd_greenrun(args) -> int:
    from masv.validation import ValidationError

    from . import greenrun as G
    from .checkpoint import kept_on_interrupt
    from .cli import _cases, _formulations, _progress
    from .greenrun_store import GreenRunStore, greenrun_key
    from .report import preflight, write_report

    amps = parse_amplitudes(args.amplitudes)
    dwell = parse_dwell(args.dwell)
    cases = _cases(args)
    if len(cases) > 2:
        raise ValidationError("--case", f"expected one or two cases (ambient, hot fire), got {len(cases)}")
    for c in cases:
        if c.kind != "fem":
            raise ValidationError("--case", f"{c.name!r} is not a FEM case (the Exudyn model needs one)")
    act = args.actuator or cases[0].hardware.actuator_names[0]
    for c in cases:
        if act not in c.hardware.actuator_names:
            raise ValidationError("--actuator", f"unknown actuator {act!r} in {c.name}; actuators: "
                                                f"{list(c.hardware.actuator_names)}")
    nl, path = cases[0].hardware.nonlinear, None
    source = f"case {cases[0].name}"
    if args.nonlinear or nl.off:
        path = args.nonlinear or G.DEFAULT_NONLINEAR
        nl, source = G.read_nonlinear(path), str(path)
    preflight(args.out, None, args.force)
    say = _progress(args)
    terms = G.terms(nl)
    sims = G.units([c.name for c in cases], nl, amps)
    say(f"green run: {len(cases)} case(s) x terms {', '.join(terms)}: {len(sims)} stepped-sine simulations of "
        f"{dwell['points']} dwells each (elements from {source})")
    store = GreenRunStore(greenrun_key(cases, args.quick, nl, path, act, amps, dwell), progress=say)
    todo = store.missing(sims)
    if len(todo) < len(sims):
        say(f"resuming: {len(sims) - len(todo)} of {len(sims)} simulations were completed by an interrupted run of "
            f"this Green Run (kept in {store.dir}); simulating the other {len(todo)}")
    with kept_on_interrupt(store, say, "simulations", "the Green Run"):
        # a case whose simulations are all kept needs no model
        forms = {c.name: _formulations(c, args.quick, say) if any(u[0] == c.name for u in todo) else None
                 for c in cases}
        results = G.run(forms, nl, amps, actuator=act, dwell=dwell, progress=say, store=store)
    reports = report_results(results, [c.name for c in cases], act, amps, dwell, source,
                             accuracy_hz=G.identification_accuracy_hz(results))
    command = "masv " + " ".join(sys.argv[1:]) if getattr(args, "argv", None) is None else "masv " + " ".join(args.argv)
    path = write_report(reports, args.out, command=command,
                        settings={"quick": args.quick, "cases": [c.name for c in cases]}, force=args.force,
                        progress=say, page=page_of(reports, act, amps))
    store.remove()                               # the report is written: nothing left to resume
    for name, t in reports[-1].tables.items():
        print(name)
        print("  " + " | ".join(t["columns"]))
        for row in t["rows"]:
            print("  " + " | ".join(f"{v:.5g}" if isinstance(v, float) else str(v) for v in row))
    print(f"report: {path / 'report.html'}")
    return 0 if all(r.passed for r in reports) else 1


SUMMARY = "green run"


def page_of(reports: list, act: str, amps) -> "Page":
    """The Green Run page: its verdict is V12's (Exudyn's stepped sine against MASV's describing
    functions, every term and amplitude); the summary section is not a case."""
    from .report import Page

    cases = [r for r in reports if r.name != SUMMARY]
    checks = [c for r in cases for c in r.checks]
    n_fail = sum(not c.passed for c in checks)
    errors = [r.name for r in cases if r.error is not None]
    if errors:
        verdict = ("error", f"GREEN RUN INCOMPLETE: {', '.join(errors)} could not run to the end")
    elif not checks:
        verdict = ("error", "GREEN RUN: NO V12 CHECK RAN")
    elif n_fail:
        verdict = ("fail", f"GREEN RUN: {n_fail} OF {len(checks)} V12 CHECKS FAILED")
    else:
        verdict = ("pass", f"GREEN RUN: EXUDYN AND MASV AGREE ({len(checks)} V12 CHECKS PASSED)")
    line = (f"apparent load resonance of {act} at {len(amps)} command amplitude(s) "
            f"({', '.join(f'{a:g}' for a in amps)} A) on {len(cases)} case(s): {', '.join(r.name for r in cases)}; "
            f"{len(checks) - n_fail} of {len(checks)} V12 checks passed")
    return Page(title="MASV Green Run report", verdict=verdict, summary_line=line, summaries=(SUMMARY,))


def report_results(results: dict, case_names: list, act: str, amps, dwell: dict, source: str,
                   accuracy_hz: float = 0.0) -> list:
    """The report sections of a green run's ``results`` (:func:`verification.greenrun.run`): per case
    the V12 checks of every term, then the summary (term-by-term table, ambient against hot fire and
    its parts, the explanation in words as findings, the figure).  ``accuracy_hz``: the stated
    accuracy of a difference of two identified notches (:func:`verification.greenrun.explain`)."""
    from masv.plots import captioned

    from . import greenrun as G
    from .checks import CaseResult
    from .suite import nonlinear as V

    reports = []
    for name in case_names:
        r = CaseResult(name, f"green run: {act}, terms {', '.join(results[name])}")
        table_rows = []
        for term, rows in results[name].items():
            tmp = CaseResult(name)
            V.record(tmp, rows, label=term)
            r.checks.extend(tmp.checks)
            r.findings.extend(tmp.findings)
            table_rows += [[term, *row] for row in tmp.tables["V12 notch against amplitude"]["rows"]]
        r.tables["V12 notch against amplitude, per term"] = {
            "columns": ["term", *V.TABLE_COLUMNS], "rows": table_rows}
        r.settings.update({"actuator": act, "amplitudes_A": list(amps), "nonlinear": source, "dwell": dwell})
        reports.append(r)
    summary = CaseResult(SUMMARY, "apparent notch against amplitude, ambient against hot fire, term by term")
    summary.tables["term by term: shift of the apparent notch from the reference's linear notch"] = \
        G.explanation(results, amps, case_names[0])
    if len(case_names) == 2:
        summary.tables["ambient against hot fire (everything on)"] = G.shift_table(results, amps, case_names[0],
                                                                                   case_names[1])
        summary.tables["ambient against hot fire: the shift's parts"] = G.shift_parts(results, amps, case_names[0],
                                                                                       case_names[1])
    summary.settings["identification_accuracy_hz"] = accuracy_hz
    if accuracy_hz > 0:
        summary.add_finding(f"identification accuracy: the stepped sine's notch differs from the linearised Exudyn "
                            f"model's by up to {accuracy_hz:.4f} Hz on the amplitude-independent terms; a term below "
                            f"this is unresolved", "info", "V12")
    for text in G.explain(results, amps, case_names[0], case_names[1] if len(case_names) == 2 else None, accuracy_hz):
        summary.add_finding(text, "info", "V12")
    summary.add_figure("greenrun_notch_vs_amplitude", captioned(
        G.figure(results, amps),
        "Green Run: the apparent load-resonance notch against the command amplitude, one panel per case, one colour "
        "per term (friction, deadband, bearing, thrust, everything on): the Exudyn stepped sine (markers) and MASV's "
        "describing functions (lines); a term that does not depend on the amplitude is a dotted horizontal line"),
        "V12")
    summary.settings.update({"cases": list(case_names), "nonlinear": source})
    reports.append(summary)
    return reports
