"""The ``masv`` command line.

Exit codes: 0 success (every check passes), 1 a check failed, a case could not run or the model is
unstable, 2 bad input (unknown case, malformed configuration, wrong arguments).

    masv verify [--case NAME ... | --config FILE ...] [--out DIR] [--json FILE] [--quick] [--force] [--all]
    masv diff A/results.json B/results.json [--json] [--rel-tol FRACTION]
    masv cases | modes | frf | margins | convergence | geometry | simplex  [--json]
    masv baseline check|update|rekey [--case NAME ... | --config FILE] [--quick] [--into DIR] [--reason TEXT]

Every command reads its command line with :func:`verification.commands_common.parse` and checks
its paths, sizes and addresses in one pass before any work (``_preflight``).
"""
from __future__ import annotations

import argparse
import dataclasses
import os
import sys

import numpy as np

from masv.validation import ValidationError

from .report.results_json import dumps   # the one JSON sanitiser (NaN/inf -> strings)


def _progress(args):
    """Progress messages go to stderr, so stdout stays a clean table or JSON document."""
    return lambda s: print(s, file=sys.stderr, flush=True)


def _cases(args):
    """The cases selected by --case/--config (default: the default case), loaded and checked by
    ``main`` before the command runs (:func:`_load_cases`)."""
    loaded = getattr(args, "loaded_cases", None)
    return list(loaded) if loaded is not None else _load_cases(args)


def _load_cases(args, default_all: bool = False):
    from .cases import DEFAULT_CASE, case_names, load_case, load_case_file

    configs = getattr(args, "config", None)
    if configs:
        return [load_case_file(c) for c in ([configs] if isinstance(configs, str) else configs)]
    names = getattr(args, "case", None) or (case_names() if default_all else [DEFAULT_CASE])
    if isinstance(names, str):
        names = [names]
    return [load_case(n) for n in names]


# -- verify ---------------------------------------------------------------------------------------

def cmd_verify(args) -> int:
    from .report import format_summary, format_table, write_report
    from .runner import run_case

    cases = _cases(args)        # every output path was checked with them (commands_common.check_command)
    say = _progress(args)
    results = []
    for case in cases:
        say(f"== case {case.name} ({'quick' if args.quick else 'default'} settings)")
        results.append(run_case(case, quick=args.quick, progress=say, baselines=args.baselines or ()))
    command = "masv " + " ".join(sys.argv[1:]) if args.argv is None else "masv " + " ".join(args.argv)
    settings = {"quick": args.quick, "cases": [c.name for c in cases]}
    print(format_table(results) if args.all else format_summary(results))
    if args.out:
        path = write_report(results, args.out, command=command, settings=settings, json_path=args.json,
                            force=args.force, progress=say)
        print(f"report: {path / 'report.html'}")
    elif args.json:
        from masv.files import atomic_write_text
        from .report import document_text, results_to_json
        atomic_write_text(args.json, document_text(results_to_json(results, command=command, settings=settings)))
    if args.json:
        print(f"json: {args.json}")
    return 0 if all(r.passed for r in results) else 1


# -- small commands -------------------------------------------------------------------------------

def cmd_cases(args) -> int:
    from .cases import DEFAULT_CASE, case_names, case_path, load_case

    rows = []
    for n in case_names():
        c = load_case(n)
        rows.append({"name": n, "kind": c.kind, "description": c.description, "file": str(case_path(n)),
                     "default": n == DEFAULT_CASE})
    if args.json:
        print(dumps(rows))
    else:
        for r in rows:
            print(f"{r['name']:22s} {r['kind']:8s} {'(default) ' if r['default'] else ''}{r['description']}")
            print(f"{'':22s} {r['file']}")
    return 0


def _settings(case, quick, zeta=None):
    """The case's settings, with ``--zeta`` replacing the structural damping by a constant modal
    ratio on every elastic mode for design work (``model = "modal"``, SPEC 4.4: not exactly
    reproducible in the multibody model; the cross-verification runs the case's
    stiffness-proportional damping)."""
    from fem_models.damping import StructuralDamping

    st = case.settings(quick)
    return st if zeta is None else dataclasses.replace(st, damping=StructuralDamping("modal", float(zeta)))


def _formulations(case, quick, say, *, zeta=None):
    """FEM mesh, system, modal data, MASV and kinematics of a FEM case (no Exudyn): the same
    :func:`verification.formulations.build` the verification runs."""
    from .formulations import build

    return build(case, _settings(case, quick, zeta), exudyn=False, progress=say)


def _model_for(args, say):
    """(case, masv model) for commands that work on the MASV model of a case (simplex or FEM)."""
    from masv.model import build_masv
    from masv.simplex import simplex_modal_data

    case = _cases(args)[0]
    zeta = getattr(args, "zeta", None)
    if zeta is not None and not (np.isfinite(zeta) and 0 <= zeta < 1):
        raise ValidationError("--zeta", f"expected a modal damping ratio in [0, 1), got {zeta!r}")
    if case.kind == "simplex":
        act, load = case.simplex
        return case, build_masv(simplex_modal_data(load), act)
    return case, _formulations(case, args.quick, say, zeta=zeta).masv


def cmd_modes(args) -> int:
    from masv.analysis import closed_loop_eigenvalues, load_resonance_modes, pendulum_modes

    say = _progress(args)
    case, model = _model_for(args, say)
    n = model.modal.n_gimbal_modes
    pm, lm = pendulum_modes(model, n), load_resonance_modes(model, n)
    ev = [e for e in closed_loop_eigenvalues(model) if e.frequency_hz < 100.0]
    out = {"case": case.name, "structural_modes_hz": model.modal.frequencies_hz.tolist(),
           "dynamic_modes": int(model.n_dynamic), "cutoff_hz": model.cutoff_hz,
           "pendulum_hz": pm.frequencies_hz.tolist(), "pendulum_dominant_actuator": list(pm.dominant_actuator),
           "load_resonance_hz": lm.frequencies_hz.tolist(), "load_resonance_dominant_actuator": list(lm.dominant_actuator),
           "closed_loop_eigenvalues_below_100_hz": [{"real": e.value.real, "imag": e.value.imag, "frequency_hz": e.frequency_hz,
                                                     "damping_ratio": e.damping_ratio} for e in ev]}
    if args.json:
        print(dumps(out))
        return 0
    f = model.modal.frequencies_hz
    print(f"{case.name}: {f.size} modes ({model.modal.n_gimbal_modes} gimbal{'' if not model.modal.n_body_modes else f' + {model.modal.n_body_modes} rigid-body'}), {model.n_dynamic} dynamic below "
          f"f_c = {model.cutoff_hz} Hz")
    print("  structural modes (gimbals free), Hz: " + ", ".join(f"{x:.3f}" for x in f[: min(f.size, 24)]))
    print("  pendulum modes (actuators as springs), Hz:")
    for x, a in zip(pm.frequencies_hz, pm.dominant_actuator):
        print(f"    {x:9.4f}   largest stroke: {a}")
    print("  load-resonance modes (actuators rigid), Hz:")
    for x, a in zip(lm.frequencies_hz, lm.dominant_actuator):
        print(f"    {x:9.4f}   largest stroke: {a}")
    print("  closed-loop eigenvalues below 100 Hz:   freq Hz   damping")
    for e in ev:
        print(f"    {e.value.real:12.4f} {e.value.imag:+12.4f}j   {e.frequency_hz:8.3f}   {e.damping_ratio:7.4f}")
    return 0


def cmd_frf(args) -> int:
    from masv import signals as sig
    from masv.frequency import frequency_response

    say = _progress(args)
    case, model = _model_for(args, say)
    names = model.actuator_names
    inp = args.input or names[0]
    if inp not in names:
        raise ValidationError("--input", f"unknown actuator {inp!r}; actuators: {list(names)}")
    outs = args.output or [sig.actuator_signal("x_a", n) for n in names] + \
        [sig.beta(e, c) for e in model.engine_names for c in ("pitch", "yaw")]
    f = np.geomspace(args.f_min, args.f_max, args.n)
    H = frequency_response(model, f, [sig.command(inp)], outs)[:, :, 0]
    # an exactly zero transfer (decoupled by symmetry) is -inf dB: the JSON writes the string "-inf"
    # and gives the real and imaginary parts too, so nothing is lost
    with np.errstate(divide="ignore"):
        mag_db = 20 * np.log10(np.abs(H))
    if args.json:
        print(dumps({"case": case.name, "input": sig.command(inp), "frequency_hz": f,
                     "responses": {o: {"magnitude_db": mag_db[:, k],
                                       "phase_deg": np.degrees(np.unwrap(np.angle(H[:, k]))),
                                       "real": H[:, k].real, "imag": H[:, k].imag}
                                   for k, o in enumerate(outs)}}))
        return 0
    print(f"{case.name}: closed-loop responses to {sig.command(inp)} (magnitude dB / phase deg)")
    sel = np.unique(np.round(np.linspace(0, f.size - 1, 12)).astype(int))   # f is log-spaced
    print("  f Hz     " + "".join(f"{o[:20]:>22s}" for o in outs))
    for i in sel:
        print(f"  {f[i]:8.3f} " + "".join(f"{mag_db[i, k]:11.2f} {np.degrees(np.angle(H[i, k])):9.1f} " for k in range(len(outs))))
    return 0


def cmd_margins(args) -> int:
    from masv.analysis import loop_break_margins

    say = _progress(args)
    case, model = _model_for(args, say)
    out = {n: loop_break_margins(model, j).as_dict() for j, n in enumerate(model.actuator_names)}
    undamped = bool(np.any((model.damping == 0) & (model.omega > 0)))     # a dynamic elastic mode with zeta = 0
    note = ("dynamic elastic modes are undamped (zeta = 0): a gain crossover at a structural resonance gives a "
            "phase margin that means nothing; rerun with --zeta (e.g. 0.01)") if undamped else None
    if args.json:
        print(dumps({"case": case.name, "margins": out, "note": note}))
        return 0
    print(f"{case.name}: servo loop break at each valve summing junction (other loops closed)")
    print(f"  {'actuator':14s} {'GM dB':>8s} {'at Hz':>8s} {'PM deg':>8s} {'at Hz':>8s}   all gain crossings Hz")
    for n, m in out.items():
        print(f"  {n:14s} {m['gain_margin_db']:8.2f} {m['phase_crossover_hz']:8.3f} {m['phase_margin_deg']:8.2f} "
              f"{m['gain_crossover_hz']:8.3f}   {', '.join(f'{x:.2f}' for x in m['gain_crossings_hz'])}")
    if note:
        print(f"  note: {note}")
    return 0


def cmd_convergence(args) -> int:
    from masv.partition import load_stiffness_convergence

    say = _progress(args)
    case = _cases(args)[0]
    conv = load_stiffness_convergence(_formulations(case, args.quick, say).modal)
    if args.out:
        from masv import plots
        from masv.files import atomic_path
        from .commands_common import check_output_file, png_metadata
        check_output_file(args.out, "--out", suffix=".png")      # again: a file may have appeared meanwhile
        with atomic_path(args.out, suffix=".png") as tmp:
            plots.ks_convergence(conv, f"{case.name}: K_s against cutoff").savefig(tmp, dpi=110, format="png",
                                                                                    metadata=png_metadata())
        say(f"plot: {args.out}")
    if args.json:
        print(dumps({"case": case.name, "cutoff_hz": conv.cutoff_hz, "actuators": list(conv.actuator_names),
                     "K_s_truncated": conv.K_s, "K_s_with_residual": conv.K_s_residual, "K_s_exact": conv.K_s_exact,
                     "K_s_modes_up_to_cutoff": conv.K_s_cumulative,
                     "definitions": {"K_s_truncated": "1/C_s: computed elastic modes above f_c static, no residual",
                                     "K_s_with_residual": "1/C_s: every mode above f_c static incl. the exact residual (SPEC 4.2)",
                                     "K_s_modes_up_to_cutoff": "1/sum of gamma^2/omega^2 over the elastic modes up to f_c",
                                     "K_s_exact": "every elastic mode static: the load stiffness K_L seen by the actuator"}}))
        return 0
    print(f"{case.name}: static load stiffness K_s (N/m, paper Eq. 52) against the cutoff f_c")
    print(f"  exact (every elastic mode static): " + ", ".join(f"{n} {k:.4e}" for n, k in zip(conv.actuator_names, conv.K_s_exact)))
    sel = np.unique(np.round(np.linspace(0, conv.cutoff_hz.size - 1, 10)).astype(int))
    print(f"  actuator {conv.actuator_names[0]}; 'static above f_c' is K_s = 1/C_s of the MASV partition (it grows as "
          "f_c passes modes), 'modes up to f_c' converges to the exact value as modes are added")
    print(f"  {'f_c Hz':>10s} {'static above f_c':>18s} {'+ exact residual':>18s} {'modes up to f_c':>18s}")
    for i in sel:
        print(f"  {conv.cutoff_hz[i]:10.2f} {conv.K_s[i, 0]:18.4e} {conv.K_s_residual[i, 0]:18.4e} {conv.K_s_cumulative[i, 0]:18.4e}")
    return 0


def cmd_figures(args) -> int:
    """``masv figures``: the paper's Figs. 5-7 of one FEM case (MASV; no Exudyn), one PNG each."""
    from pathlib import Path

    from masv.files import atomic_path

    from .commands_common import check_output_pngs, png_is_ours, png_metadata
    from .paper_figures import paper_figures
    from .preflight import single_case

    single_case(args)
    case = _cases(args)[0]
    if case.kind != "fem":
        raise ValidationError("--case", f"case {case.name!r} is a {case.kind!r} case; the paper's figures need a FEM case")
    out = Path(args.out)
    label = f"{case.name}{'-quick' if args.quick else ''}"
    check_output_pngs(out, f"{label}-")              # also in the validation pass: before the work
    say = _progress(args)
    f = _formulations(case, args.quick, say)
    figs = paper_figures(f)
    for name in figs:                                # a file of the user's that appeared meanwhile
        path = out / f"{label}-{name}.png"
        if path.exists() and not png_is_ours(path):
            raise ValidationError("--out", f"{path} exists and was not written by masv; refusing to replace it")
    out.mkdir(parents=True, exist_ok=True)
    for name, (fig, _) in figs.items():
        path = out / f"{label}-{name}.png"
        with atomic_path(path, suffix=".png") as tmp:
            fig.savefig(tmp, dpi=110, format="png", metadata=png_metadata())
        print(path)
    return 0


def cmd_geometry(args) -> int:
    from .formulations import kinematics_of

    case = _cases(args)[0]
    if case.kind != "fem":
        raise ValidationError("case", "geometry needs a FEM case (hardware with engines and actuators)")
    hw = case.hardware
    kin = kinematics_of(case)
    q0 = kin.neutral()
    G = kin.stroke_jacobian(q0)
    arms = kin.moment_arms()
    rows = []
    for j, a in enumerate(hw.actuators):
        rows.append({"actuator": a.name, "engine": a.engine, "a": a.structure_point.tolist(), "b": a.engine_point.tolist(),
                     "length_m": a.length, "p": a.line_of_action.tolist(), "moment_arm_pitch_m": float(arms[j, 0]),
                     "moment_arm_yaw_m": float(arms[j, 1])})
    eng = [{"engine": e.name, "gimbal": e.gimbal.tolist(), "pitch_axis": e.pitch_axis.tolist(), "yaw_axis": e.yaw_axis.tolist(),
            "inertia_about_gimbal_axes": kin.engine_inertia_about_gimbal()[i].tolist()} for i, e in enumerate(hw.engines)]
    if args.json:
        print(dumps({"case": case.name, "actuators": rows, "engines": eng, "stroke_jacobian": G}))
        return 0
    e_of = [list(hw.engine_names).index(a.engine) for a in hw.actuators]
    dev = max(abs(G[j, 2 * e_of[j] + k] - arms[j, k]) for j in range(len(rows)) for k in range(2))
    print(f"{case.name}: actuator geometry at null. Attach points, lengths and lines of action from the hardware "
          f"description; moment arms by the closed form p . (axis x (b - G)); Pinocchio's stroke Jacobian G(0) "
          f"agrees with them to {dev:.1e} m")
    print(f"  {'actuator':12s} {'a (m)':>26s} {'b (m)':>26s} {'L m':>7s} {'arm pitch':>10s} {'arm yaw':>9s}")
    for r in rows:
        print(f"  {r['actuator']:12s} {str(np.round(r['a'], 3)):>26s} {str(np.round(r['b'], 3)):>26s} {r['length_m']:7.3f} "
              f"{r['moment_arm_pitch_m']:10.4f} {r['moment_arm_yaw_m']:9.4f}")
    for e in eng:
        J = np.asarray(e["inertia_about_gimbal_axes"])
        print(f"  engine {e['engine']}: gimbal {np.round(e['gimbal'], 3)}, inertia about pitch/yaw axes {J[0, 0]:.1f} / {J[1, 1]:.1f} kg m^2")
    return 0


def cmd_baseline(args) -> int:
    from .baseline import find_baseline, baseline_checks, rekey, store_baseline
    from .runner import fem_frequencies
    from .suite.simplex import simplex_frequencies

    cases = _cases(args)
    if args.action == "rekey":
        written = rekey(cases, args.into)
        print(dumps({"written": [str(p) for p in written]}) if args.json else
              "\n".join(f"re-keyed: {p}" for p in written) or "nothing to re-key")
        return 0
    say = _progress(args)
    failed = False
    report = {}
    for case in cases:
        n = case.name
        if case.kind == "simplex":
            vals = simplex_frequencies(*case.simplex)
        else:
            vals = fem_frequencies(_formulations(case, args.quick, say).masv)
        if args.action == "update":
            p = store_baseline(case, args.quick, vals, args.into, reason=args.reason)
            report[n] = {"written": str(p), "values": vals}
            if not args.json:
                print(f"{n}: baseline written to {p}")
        else:
            found = find_baseline(case, args.quick, [args.into] if args.into else ())
            if found is None:
                report[n] = {"status": "missing"}
                failed = True
                if not args.json:
                    print(f"{n}: no stored baseline for this input as written and these settings "
                          f"({'quick' if args.quick else 'default'})")
                continue
            data, path = found
            checks = baseline_checks(data["values"], vals, data.get("created", "?"))
            ok = all(c.passed for c in checks)
            failed |= not ok
            report[n] = {"status": "pass" if ok else "fail", "file": str(path), "checks": [c.as_dict() for c in checks]}
            if not args.json:
                print(f"{n}: {'PASS' if ok else 'FAIL'} ({sum(c.passed for c in checks)}/{len(checks)} within 0.1 %)")
                for c in checks:
                    if not c.passed:
                        print(f"    {c.quantity}: baseline {c.reference:.6g} Hz, now {c.value:.6g} Hz ({c.error:.3%})")
    if args.json:
        print(dumps(report))
    return 1 if failed else 0


def cmd_simplex(args) -> int:
    from .simplex_case import format_simplex_summary, load_simplex_config, simplex_summary
    from masv.params import rs25_reference

    actuator, load = load_simplex_config(args.config) if args.config else rs25_reference()
    s = simplex_summary(actuator, load)
    print(dumps(s) if args.json else format_simplex_summary(s))
    return 0 if s["stable"] else 1


def cmd_diff(args) -> int:
    from .results_diff import diff_files, format_diff

    d = diff_files(args.a, args.b, rel_tol=args.rel_tol)
    if args.json:
        print(dumps(d))
    else:
        print(format_diff(d), end="")
    return 1 if d["changed"] else 0


# -- parser ---------------------------------------------------------------------------------------

def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="masv", description="MASV thrust-vector-control model and its multibody cross-verification")
    sub = p.add_subparsers(dest="command", required=True)

    def case_args(s, many=False):
        g = s.add_mutually_exclusive_group()
        # always "append", so that a repeated --case is seen and refused by the one-case commands
        # (preflight.single_case) instead of silently keeping the last
        g.add_argument("--case", action="append",
                       help="embedded case name (see `masv cases`)" + ("; repeat for several, each is run" if many else
                                                                        "; one case (a repeated --case is refused)"))
        if many:
            g.add_argument("--config", action="append",
                           help="a case TOML file (copy an embedded one and edit it); repeat for several, each is run")
        else:
            g.add_argument("--config", help="a case TOML file (copy an embedded one and edit it); one file (a "
                                            "repeated --config is refused)")
        s.add_argument("--quick", action="store_true", help="coarse meshes and fewer modes (the case's [quick] table)")

    def zeta_arg(s):
        s.add_argument("--zeta", type=float, default=None,
                       help="constant modal damping ratio of every elastic mode, for design work (default: the "
                            "case's structural damping, 0.5 %% at the load resonance, stiffness proportional); "
                            "a constant modal ratio has no exact counterpart in the multibody model")

    s = sub.add_parser("verify", help="run the verification checks V1-V11 and write the report")
    case_args(s, many=True)
    s.add_argument("--out", default="masv-report",
                   help="output directory for report.html, results.json, report.txt and plots (default: ./masv-report; "
                        "an existing directory is replaced only once the new report is complete, and only when "
                        "masv wrote it)")
    s.add_argument("--json", help="also write results.json to this file")
    s.add_argument("--baselines", action="append", metavar="DIR",
                   help="a directory of V11 baselines (from `masv baseline update --into DIR`), searched before the "
                        "embedded ones; repeatable")
    s.add_argument("--force", action="store_true",
                   help="write into an --out directory that masv did not write: the report's files are added "
                        "(each replaced atomically), no other file is touched or removed")
    s.add_argument("--all", action="store_true",
                   help="print every check's row on the terminal (default: failures and warnings first, then one "
                        "line per check id and the verdict, within 100 columns)")
    s.set_defaults(func=cmd_verify)

    s = sub.add_parser("diff", help="what changed between two results.json files (regression review)")
    s.add_argument("a", metavar="A", help="the earlier results.json")
    s.add_argument("b", metavar="B", help="the later results.json")
    s.add_argument("--rel-tol", type=float, default=0.1, metavar="FRACTION",
                   help="report values and errors that moved by more than this fraction of their check's "
                        "tolerance (default 0.1)")
    s.add_argument("--json", action="store_true", help="print the differences as JSON")
    s.set_defaults(func=cmd_diff)

    s = sub.add_parser("cases", help="list the embedded cases")
    s.add_argument("--json", action="store_true")
    s.set_defaults(func=cmd_cases)

    for name, func, hlp in (("modes", cmd_modes, "structural, pendulum and load-resonance modes, closed-loop eigenvalues"),
                            ("margins", cmd_margins, "loop-break gain/phase margins per actuator"),
                            ("geometry", cmd_geometry, "actuator attach points, lines of action and moment arms")):
        s = sub.add_parser(name, help=hlp)
        case_args(s)
        if name != "geometry":
            zeta_arg(s)
        s.add_argument("--json", action="store_true")
        s.set_defaults(func=func)

    s = sub.add_parser("frf", help="closed-loop frequency responses to one actuator's command")
    case_args(s)
    zeta_arg(s)
    s.add_argument("--input", help="actuator whose i_c is the input (default: the first)")
    s.add_argument("--output", action="append", help="output signal name (repeatable; default: all strokes and gimbal angles)")
    s.add_argument("--f-min", type=float, default=0.1, help="Hz")
    s.add_argument("--f-max", type=float, default=100.0, help="Hz")
    s.add_argument("-n", type=int, default=400, help="number of frequencies")
    s.add_argument("--json", action="store_true")
    s.set_defaults(func=cmd_frf)

    s = sub.add_parser("convergence", help="K_s against cutoff frequency (paper Figure 6)")
    case_args(s)
    s.add_argument("--out", help="write the plot to this PNG file (a new file, or one masv wrote: a file of the "
                                 "user's is never replaced)")
    s.add_argument("--json", action="store_true")
    s.set_defaults(func=cmd_convergence)

    s = sub.add_parser("figures", help="the paper's Figs. 5-7 (loop break Nichols, K_s against cutoff, piston x_a/i_c) as PNG files")
    case_args(s)
    s.add_argument("--out", default=".", help="directory the PNG files are written into (created if missing; "
                                              "nothing in it is deleted; a file of the same name is replaced only "
                                              "when masv wrote it, else the run is refused before the work)")
    s.set_defaults(func=cmd_figures)

    s = sub.add_parser("baseline", help="check or update the stored V11 baselines (found by the input as written, "
                                        "not by name)")
    s.add_argument("action", choices=["check", "update", "rekey"],
                   help="check: compare with the stored baseline; update: store one; rekey: rewrite the stored "
                        "baselines of the cases under the current key definition, values unchanged")
    g = s.add_mutually_exclusive_group()
    g.add_argument("--case", action="append", help="case name (repeatable; default: every embedded case)")
    g.add_argument("--config", help="a case TOML file")
    s.add_argument("--into", metavar="DIR",
                   help="directory of the baselines (default: the package's verification/baselines); "
                        "check looks there first, then in the package")
    s.add_argument("--reason", metavar="TEXT",
                   help="update: why the baseline changes (required; stored in the baseline file with the values "
                        "it replaces)")
    s.add_argument("--quick", action="store_true")
    s.add_argument("--json", action="store_true")
    s.set_defaults(func=cmd_baseline)

    from .import_cmd import add_parsers as add_import_export    # masv import / export (fem_models.io)
    add_import_export(sub)

    s = sub.add_parser("simplex", help="pendulum/load resonance, eigenvalues, antiresonance and margins of the simplex actuator")
    s.add_argument("--config", help="TOML with [actuator] (preset/overrides or all fields) and [load] (J_n, R, K_L, K_n, D_n)")
    s.add_argument("--json", action="store_true", help="print JSON instead of a table")
    s.set_defaults(func=cmd_simplex)

    from .sweep.command import add_parser as add_sweep_parser
    add_sweep_parser(sub, case_args)
    from .correlate_command import add_parser as add_correlate   # masv correlate
    add_correlate(sub, case_args)
    from .greenrun_command import add_parser as add_greenrun     # masv greenrun
    add_greenrun(sub, case_args)
    from .commands_common import refuse_repeated
    refuse_repeated(p)
    return p


class Terminated(BaseException):
    """SIGTERM, raised in the main thread so that ``finally`` blocks remove their temporaries."""


def _on_sigterm(signum, frame):
    raise Terminated()


def _preflight(args) -> None:
    """The one validation pass before any computation (verification.preflight): options, then
    every case the command will run, with the settings of the run."""
    from . import preflight
    from .commands_common import check_command

    preflight.check_args(args)
    if args.command == "simplex":
        from masv.params import rs25_reference
        from .simplex_case import load_simplex_config
        preflight.check_simplex(*(load_simplex_config(args.config) if args.config else rs25_reference()),
                                where=f"{args.config}:simplex" if args.config else "simplex")
        return
    if args.command in ("cases", "diff", "import"):     # no case: their own arguments are checked
        return
    cases = _load_cases(args, default_all=args.command == "baseline")
    for case in cases:
        if args.command not in ("geometry", "export"):   # geometry meshes nothing; export checks its --maxh
            preflight.check_case(case, getattr(args, "quick", False))
        if args.command == "frf":
            preflight.check_frf_signals(case, args)
    check_command(args, cases)
    args.loaded_cases = cases


def _internal_error(exc: BaseException) -> int:
    """Exit 3: a fault of this program, never a failed check.  The traceback goes to a log file."""
    import tempfile
    import traceback

    text = "".join(traceback.format_exception(type(exc), exc, exc.__traceback__))
    try:
        fd, path = tempfile.mkstemp(prefix="masv-internal-error-", suffix=".log")
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            f.write(f"masv {' '.join(sys.argv[1:])}\n{text}")
        where = f"traceback written to {path}"
    except OSError:
        where = "the traceback could not be written to a log file"
    print(f"masv: internal error ({type(exc).__name__}: {exc}); {where}; please report it", file=sys.stderr)
    return 3


def _fast_exudyn() -> None:
    """Use Exudyn's fast module (no range checks, the same numbers, ~1.7x faster on these models)
    for the command line's runs, unless Exudyn is already imported (a caller chose) or
    ``MASV_EXUDYN_CHECKED=1`` asks for the checked module.  It must be decided before the first
    ``import exudyn``."""
    if "exudyn" not in sys.modules and os.environ.get("MASV_EXUDYN_CHECKED", "") != "1":
        sys.exudynFast = True


def main(argv=None) -> int:
    """Exit codes: 0 success, 1 a check failed / a case errored / unstable, 2 bad input (before any
    work: the message names the field), 3 internal error (traceback in a log file), 130 SIGINT,
    143 SIGTERM.  No input gives a traceback."""
    import signal
    import threading

    _fast_exudyn()
    previous = None
    if threading.current_thread() is threading.main_thread():
        previous = signal.signal(signal.SIGTERM, _on_sigterm)
    try:
        from .commands_common import parse

        parser = build_parser()
        try:
            args = parse(parser, argv)
        except SystemExit as exc:       # argparse exits 2 on bad usage, 0 for --help
            return exc.code if isinstance(exc.code, int) else 2
        args.argv = argv
        _preflight(args)
        return args.func(args)
    except ValidationError as exc:
        print(f"masv: error: {exc}", file=sys.stderr)
        return 2
    except BrokenPipeError:         # `masv frf | head`: the reader stopped, not an error of ours
        sys.stderr = open(os.devnull, "w")       # silence Python's flush-at-exit complaint
        return 0
    except OSError as exc:          # a path of the user's: unreadable input, unwritable output
        print(f"masv: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("masv: interrupted", file=sys.stderr)
        return 130
    except Terminated:
        print("masv: terminated", file=sys.stderr)
        return 143
    except Exception as exc:        # noqa: BLE001 - anything else is ours: exit 3, never a traceback
        return _internal_error(exc)
    finally:
        if previous is not None:
            signal.signal(signal.SIGTERM, previous)


if __name__ == "__main__":
    sys.exit(main())
