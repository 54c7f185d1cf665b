"""Green Run programme: the apparent load resonance against command amplitude,
ambient against hot fire, explained term by term.

For each case (e.g. ``core-stage-ambient`` and ``core-stage-hotfire``: the same article without
and with 1.86 MN thrust per engine) and each *term* of a set of nonlinear elements
(:class:`fem_models.hardware.nonlinear.Nonlinear`), the V12 programme
(:func:`verification.suite.nonlinear.run`: stepped-sine dwells around the notch on the Exudyn
model, the same test by MASV with describing functions) at every command amplitude:

* ``linear``: no nonlinear element (the linear model; the notch does not depend on amplitude, so it
  is simulated at one amplitude only);
* each element alone (``friction``, ``deadband``, ``bearing``; the bearing is linear, one amplitude);
* ``all``: every element together.

The *thrust* term is the hot-fire linear notch minus the ambient linear notch.  The explanation
table gives, per amplitude and case, the shift of the apparent notch from the ambient linear one
attributed to each term (``term alone - linear`` of that case, plus thrust for hot fire), their
sum, the shift with everything on and the interaction (``all - linear - sum of the element
terms``), for Exudyn and for MASV; and the ambient-against-hot-fire shift of the apparent notch,
split into its parts (:func:`shift_parts`: the thrust, and how much each element's term and the
interaction differ between the two cases; they sum to the shift exactly), with the explanation in
words (:func:`explain`, from the same numbers).

Every number comes from the simulations of this run or, for a run resumed after an interruption,
from the simulations of the interrupted run of the same command, kept as they completed
(``store``: :mod:`verification.greenrun_store`); each simulation is independent of the others
(every one starts from the Exudyn model's static equilibrium, whether the model is new or has run
other amplitudes before), so a resumed run has the numbers of an uninterrupted one.
"""
from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np
import tomllib
from matplotlib.figure import Figure

from fem_models.hardware.nonlinear import Nonlinear, nonlinear_from_dict
from masv.validation import ValidationError

from .suite import nonlinear as V

#: The shipped representative elements (used when the case's hardware has none).
DEFAULT_NONLINEAR = Path(__file__).resolve().parent / "nonlinear" / "green-run.toml"
ELEMENTS = ("friction", "deadband", "bearing", "load_spring")
LINEAR_TERMS = ("linear", "bearing")             # amplitude-independent: one amplitude suffices


def read_nonlinear(path) -> Nonlinear:
    """The ``[nonlinear]`` table of a TOML file (strict types; errors name ``FILE:nonlinear.x.y``)."""
    p = Path(path)
    try:
        data = tomllib.loads(p.read_text(encoding="utf-8-sig"))
    except FileNotFoundError:
        raise ValidationError("--nonlinear", f"no such file: {str(p)!r}") from None
    except (UnicodeDecodeError, tomllib.TOMLDecodeError) as exc:
        raise ValidationError("--nonlinear", f"{str(p)!r} is not a UTF-8 TOML file: {exc}") from None
    if set(data) != {"nonlinear"}:
        raise ValidationError(f"{p}", f"expected exactly one [nonlinear] table, got tables {sorted(data)}")
    nl = nonlinear_from_dict(f"{p}:nonlinear", data["nonlinear"])
    if nl.off:
        raise ValidationError(f"{p}:nonlinear", "expected at least one nonlinear element")
    return nl


def terms(nl: Nonlinear) -> dict[str, Nonlinear]:
    """``linear``, each element of ``nl`` alone, and ``all`` (when there are two or more)."""
    out = {"linear": Nonlinear()}
    present = [e for e in ELEMENTS if getattr(nl, e) is not None]
    for e in present:
        out[e] = Nonlinear(**{e: getattr(nl, e)})
    if len(present) > 1:
        out["all"] = nl
    return out


def term_amplitudes(term: str, amplitudes) -> list:
    """The amplitudes a term is simulated at: all, or the middle one for an amplitude-independent term."""
    return [amplitudes[len(amplitudes) // 2]] if term in LINEAR_TERMS else list(amplitudes)


def units(case_names, nl: Nonlinear, amplitudes) -> list[tuple]:
    """The simulations of a run, ``(case, term, amplitude)``, in the order :func:`run` does them."""
    ts = terms(nl)
    # cheapest first (linear terms, then the elements alone, then all on), case by case within a
    # term: a long run that is stopped has the thrust and single-element shifts already logged
    order = sorted(ts, key=lambda t: (t not in LINEAR_TERMS, t == "all"))
    return [(name, t, a) for t in order for name in case_names for a in term_amplitudes(t, amplitudes)]


def run(formulations: dict, nl: Nonlinear, amplitudes, actuator: str | None = None, dwell: dict | None = None,
        progress=None, store=None) -> dict:
    """``{case: {term: rows}}`` (rows of :func:`verification.suite.nonlinear.run`) for every case's
    formulations (``{case name: Formulations}``, built with ``exudyn=False``).  ``store``
    (:class:`verification.greenrun_store.GreenRunStore`): the simulations it holds are taken from it,
    the others are simulated and kept in it as each completes (a case whose simulations it holds
    all may have ``None`` for its formulations)."""
    ts = terms(nl)
    done = {name: {} for name in formulations}
    for name, term, _ in units(list(formulations), nl, amplitudes):
        if term not in done[name]:
            done[name][term] = _term_rows(formulations[name], name, term, ts[term], term_amplitudes(term, amplitudes),
                                          actuator, dwell, progress, store)
    return {name: {t: done[name][t] for t in ts} for name in formulations}


def _term_rows(f, name: str, term: str, elements: Nonlinear, amps: list, actuator, dwell, progress, store) -> list:
    """The rows of one term on one case at ``amps``: the kept ones, the others simulated."""
    say = progress or (lambda s: None)
    kept = {a: store.get(name, term, a) for a in amps} if store is not None else {}
    todo = [a for a in amps if kept.get(a) is None]
    if len(todo) < len(amps):
        say(f"{name}: {term} at {', '.join(f'{a:g}' for a in amps if a not in todo)} A: kept from an interrupted "
            "run of this Green Run")
    if not todo:
        return [kept[a] for a in amps]
    say(f"{name}: {term} at {', '.join(f'{a:g}' for a in todo)} A")
    hw = dataclasses.replace(f.hardware, nonlinear=elements)

    def complete(row):
        if term in LINEAR_TERMS:
            row["exudyn_linearised_notch_hz"] = linearised_notch_hz(f, hw, row["actuator"])
        if store is not None:
            store.put(name, term, row["amplitude_A"], row)

    new = dict(zip(todo, V.run(f, hw, todo, actuator=actuator, dwell=dwell, progress=progress, on_row=complete)))
    return [kept.get(a) or new[a] for a in amps]


def linearised_notch_hz(f, hardware, actuator: str, band_hz=(1.0, 40.0)) -> float:
    """The notch of the linearised Exudyn model of ``hardware`` (its linear elements: the bearing),
    Hz: what the stepped sine identifies on an amplitude-independent term, exactly."""
    from multibody.exudyn_model import build_exudyn_model

    from .formulations import exudyn_damping, linearise
    from .identify import linear_notch_hz

    st = f.settings
    ex = build_exudyn_model(f.mesh, hardware, n_modes=st.cb_modes, static_modes=st.static_modes,
                            structure_body="auto", **exudyn_damping(f.damping))    # as V12's (suite.nonlinear.run)
    return linear_notch_hz(linearise(ex, equilibrium=False).ss, actuator, band_hz)


def identification_accuracy_hz(results: dict) -> float:
    """The stepped sine's accuracy, Hz: the largest difference between the identified and the
    linearised Exudyn notch over the amplitude-independent rows (``linear``, ``bearing``) that carry
    one (0 when none does).  The identification's bias is of this size and largely common to notches
    identified the same way, so a term (a difference of two notches) is resolved above it."""
    d = [abs(r["exudyn_notch_hz"] - r["exudyn_linearised_notch_hz"]) for res in results.values()
         for t in LINEAR_TERMS for r in res.get(t, []) if math.isfinite(r.get("exudyn_linearised_notch_hz", math.nan))]
    return max(d, default=0.0)


def _at(rows, amp, key):
    """The value of ``key`` at amplitude ``amp`` (a one-row, amplitude-independent term: its value)."""
    if len(rows) == 1:
        return rows[0][key]
    return next(r[key] for r in rows if r["amplitude_A"] == amp)


def explanation(results: dict, amplitudes, reference: str) -> dict:
    """The term-by-term table (module docstring): shifts in Hz from ``reference``'s linear notch."""
    cols = ["case", "amplitude A", "source", "linear notch Hz", "thrust Hz"]
    some = next(iter(results.values()))
    elems = [t for t in some if t not in ("linear", "all")]
    cols += [f"{e} Hz" for e in elems] + ["sum of terms Hz", "all on: shift Hz", "interaction Hz", "all on: notch Hz"]
    rows = []
    for src, key in (("Exudyn", "exudyn_notch_hz"), ("MASV DF", "masv_df_notch_hz")):
        f_ref = _at(results[reference]["linear"], None, key)
        for case, res in results.items():
            lin = _at(res["linear"], None, key)
            thrust = lin - f_ref
            for a in amplitudes:
                d = [_at(res[e], a, key) - lin for e in elems]
                s = thrust + sum(d)
                all_on = _at(res["all"], a, key) if "all" in res else lin + sum(d)
                rows.append([case, a, src, lin, thrust, *d, s, all_on - f_ref, all_on - f_ref - s, all_on])
    return {"columns": cols, "rows": rows}


def shift_table(results: dict, amplitudes, reference: str, other: str) -> dict:
    """The ambient-against-hot-fire shift of the apparent notch (everything on), per amplitude."""
    cols = ["amplitude A", f"{reference} Exudyn Hz", f"{other} Exudyn Hz", "shift Exudyn Hz",
            f"{reference} MASV DF Hz", f"{other} MASV DF Hz", "shift MASV DF Hz"]
    top = "all" if "all" in results[reference] else list(results[reference])[-1]
    rows = []
    for a in amplitudes:
        e0, e1 = _at(results[reference][top], a, "exudyn_notch_hz"), _at(results[other][top], a, "exudyn_notch_hz")
        m0, m1 = _at(results[reference][top], a, "masv_df_notch_hz"), _at(results[other][top], a, "masv_df_notch_hz")
        rows.append([a, e0, e1, e1 - e0, m0, m1, m1 - m0])
    return {"columns": cols, "rows": rows}


def shift_parts(results: dict, amplitudes, reference: str, other: str) -> dict:
    """The ambient-against-hot-fire shift (everything on) split into its parts, per amplitude and
    source: the thrust term, and ``other``'s minus ``reference``'s value of each element's term and of
    the interaction (:func:`explanation`); the parts sum to the shift exactly."""
    ex = explanation(results, amplitudes, reference)
    c = ex["columns"]
    elems = c[c.index("thrust Hz") + 1:c.index("sum of terms Hz")]
    by = {(r[0], r[1], r[2]): dict(zip(c, r)) for r in ex["rows"]}
    cols = ["amplitude A", "source", "thrust Hz", *elems, "interaction Hz", "shift Hz"]
    rows = []
    for src in ("Exudyn", "MASV DF"):
        for a in amplitudes:
            r0, r1 = by[(reference, a, src)], by[(other, a, src)]
            parts = [r1["thrust Hz"] - r0["thrust Hz"], *(r1[e] - r0[e] for e in elems),
                     r1["interaction Hz"] - r0["interaction Hz"]]
            rows.append([a, src, *parts, r1["all on: shift Hz"] - r0["all on: shift Hz"]])
    return {"columns": cols, "rows": rows}


def explain(results: dict, amplitudes, reference: str, other: str | None = None, accuracy_hz: float = 0.0) -> list:
    """The term-by-term explanation in words, from :func:`explanation` and :func:`shift_parts`
    (one sentence per source and amplitude, and per amplitude for the shift).  ``accuracy_hz``: the
    identification's stated accuracy of a difference of two notches (Exudyn's; MASV's notches are
    computed, not identified); terms below it are called unresolved, and the terms are said to add
    when the interaction is below it or below a quarter of the largest element term but the dominant one."""
    ex = explanation(results, amplitudes, reference)
    c = ex["columns"]
    elems = [e[:-3] for e in c[c.index("thrust Hz") + 1:c.index("sum of terms Hz")]]
    out = []

    def hz(x):
        return f"{x:+.3f} Hz"

    for row in ex["rows"]:
        r = dict(zip(c, row))
        acc = accuracy_hz if r["source"] == "Exudyn" else 0.0      # MASV's notches are not identified
        terms = {e: r[f"{e} Hz"] for e in elems}
        big = max(terms, key=lambda e: abs(terms[e]))
        small = [f"{e} {hz(v)}" + (" (unresolved)" if abs(v) < acc else "") for e, v in terms.items() if e != big]
        inter = r["interaction Hz"]
        adds = abs(inter) < max(acc, 0.25 * max(abs(v) for e, v in terms.items() if e != big) if len(terms) > 1 else 0.0)
        txt = (f"{r['case']} at {r['amplitude A']:g} A ({r['source']}): everything on moves the apparent notch "
               f"{hz(r['all on: shift Hz'])} from {reference}'s linear one; the largest term is the {big} "
               f"({hz(terms[big])}), then " + ", ".join(small) + (f", thrust {hz(r['thrust Hz'])}" if r["thrust Hz"] else "")
               + f"; the interaction is {hz(inter)}: the terms "
               + ("add" if adds else "do not add") + ".")
        if not adds and len(terms) > 1:
            rest = sum(v for e, v in terms.items() if e != big)
            txt += (f" With the {big} on, the other elements move the notch by {hz(rest + inter)} "
                    f"instead of their {hz(rest)} alone.")
        out.append(txt)
    if other is not None:
        sp = shift_parts(results, amplitudes, reference, other)
        cs = sp["columns"]
        for row in sp["rows"]:
            r = dict(zip(cs, row))
            parts = {k[:-3]: v for k, v in r.items() if k.endswith(" Hz") and k != "shift Hz"}
            top = max(parts, key=lambda k: abs(parts[k]))
            rest = ", ".join(f"{k} {hz(v)}" for k, v in parts.items() if k != top)
            out.append(f"{reference} against {other} at {r['amplitude A']:g} A ({r['source']}), everything on: "
                       f"{hz(r['shift Hz'])}.  It is made by the {top} ({hz(parts[top])}); the change between the "
                       f"cases of the other terms: {rest}.")
    return out


def figure(results: dict, amplitudes) -> Figure:
    """Apparent notch against command amplitude: one panel per case, one colour per term (Exudyn
    markers, MASV describing-function lines; the amplitude-independent terms as horizontal lines)."""
    fig = Figure(figsize=(7.5, 3.6 * len(results)), layout="constrained")
    axes = np.atleast_1d(fig.subplots(len(results), 1, sharex=True))
    a = np.asarray(amplitudes, float)
    for ax, (case, res) in zip(axes, results.items()):
        for k, (term, rows) in enumerate(res.items()):
            c = f"C{k}"
            ex = np.array([_at(rows, x, "exudyn_notch_hz") for x in a])
            ms = np.array([_at(rows, x, "masv_df_notch_hz") for x in a])
            ax.semilogx(a, ms, "-", color=c, label=f"{term}: MASV DF")
            ax.semilogx([r["amplitude_A"] for r in rows], [r["exudyn_notch_hz"] for r in rows], "o", color=c,
                        label=f"{term}: Exudyn")
            if len(rows) == 1:
                ax.semilogx(a, ex, ":", color=c, lw=0.8)
        ax.set_title(case, fontsize=10)
        ax.set_ylabel("apparent notch, Hz")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=7, ncol=2)
    axes[-1].set_xlabel("command amplitude, A")
    return fig


def check_amplitudes(values) -> tuple:
    """Command amplitudes: finite, positive, distinct, increasing, at most 8 (A)."""
    out = []
    for v in values:
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or v <= 0:
            raise ValidationError("--amplitudes", f"expected positive amplitudes in A, got {v!r}")
        out.append(float(v))
    if not 1 <= len(out) <= 8 or sorted(set(out)) != out:
        raise ValidationError("--amplitudes", f"expected 1 to 8 distinct increasing amplitudes, got {out}")
    return tuple(out)
