"""How good a correlation is, and whether the measured data mean what their columns say.

Before the fit (:func:`check_units`, :func:`unit_findings`), against the nominal model:

* a linear ``magnitude`` column that is dB (its values read as dB lie within
  :data:`DB_MATCH_DB` of the model, read as linear more than :data:`DB_REFUSE_DB` away) is refused,
  and so are data more than :data:`IMPOSSIBLE_DB` from the model (not the same quantity);
* a magnitude more than :data:`RANGE_WARN_DB` from the model (median over the band) is warned: a
  unit (mm/A for m/A), the actuator or the gain is wrong;
* a ``phase_deg`` column whose values all lie within +-pi and that fits the model far better read
  as radians is warned (and a ``phase_rad`` column that fits far better as degrees).

After the fit (:func:`assess`): the verdict is the fit's quality, judged by

* the RMS residual against the noise of the data (:func:`verification.correlate.noise_estimate`):
  a ratio above :data:`RATIO_OK` is a systematic misfit, the model does not describe the data.
  The estimate assumes errors independent from one frequency to the next (H1 estimates at
  separate bins); data smoothed or interpolated over frequency understate the noise, and the
  ratio then overstates the misfit;
* every parameter determined by the data and inside its search range (a value at a bound means
  the data ask for one outside it);
* the fit not worse than the nominal model;

each a row of the report (id "FIT"), and warnings for what makes an interval mean nothing (zero
width: data without noise).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from masv.validation import ValidationError

from .checks import Finding, bound_check, flag_check

#: Largest accepted ratio of the RMS residual to the estimated noise.  For white noise the ratio
#: is 1 within about ``1 / sqrt(n)`` (n frequencies); a smooth model error makes it grow.
RATIO_OK = 1.5
#: A residual below this is an exact fit (noise-free data): its intervals have no meaning.
EXACT_RMS = 1e-9
#: A 95 % interval wider than this factor (high / low) is warned as poorly determined.
WIDE_FACTOR = 10.0
#: A magnitude this far (dB, median) from the nominal model is warned.
RANGE_WARN_DB = 20.0
#: A phase column is suspected of the wrong unit only when its median error exceeds this (deg).
PHASE_WARN_DEG = 10.0
#: Data this far (dB, median) from the model are refused: no unit mistake (um for m is 120 dB)
#: goes so far, and the relative residual would overflow.
IMPOSSIBLE_DB = 200.0
#: A linear magnitude this far from the model (dB) whose values read as dB lie within
#: ``DB_MATCH_DB`` of it is refused as dB.
DB_REFUSE_DB, DB_MATCH_DB = 40.0, 10.0


@dataclass(frozen=True)
class Assessment:
    """The verdict of a correlation: CSS class ("pass", "critical" for warnings, "fail"), its text,
    a one-line summary, the criteria as checks and the findings."""

    verdict_class: str
    verdict_text: str
    summary_line: str
    checks: list
    findings: list

    @property
    def passed(self) -> bool:
        return self.verdict_class != "fail"


def _median_db(H, H_ref) -> float:
    return float(np.median(20 * np.log10(np.abs(H) / np.abs(H_ref))))


def check_units(meas, H_nominal) -> None:
    """Refuse a linear magnitude column that holds dB, and data so far from the model
    (:data:`IMPOSSIBLE_DB`) that they cannot be the same transfer (module docstring)."""
    off = _median_db(meas.H, H_nominal)
    if not abs(off) <= IMPOSSIBLE_DB:
        raise ValidationError(f"{meas.source}:H", f"the measured magnitude lies {off:+.0f} dB from the nominal model "
                              f"(median over the band; more than {IMPOSSIBLE_DB:g} dB): not the transfer x_a / i_c "
                              "in the stated unit (m/A unless stated); check the unit and the quantity")
    if meas.form != "magnitude":
        return
    name = meas.columns["mag"][0]
    raw = meas.raw[name]
    factor = float(np.median(np.abs(meas.H) / raw))
    if abs(off) <= DB_REFUSE_DB or np.any(np.abs(raw) > 400):
        return
    as_db = _median_db(10.0 ** (raw / 20) * factor, H_nominal)
    if abs(as_db) < DB_MATCH_DB:
        raise ValidationError(f"{meas.source}:{name}", f"the values look like dB: read as linear they lie {off:+.0f} dB "
                                                       f"from the model, read as dB {as_db:+.1f} dB; name the column "
                                                       "magnitude_db (or state its unit, 'magnitude [dB]')")


def unit_findings(meas, H_nominal) -> list:
    """Warnings about data that look unlike what their columns say (module docstring)."""
    out = []
    off = _median_db(meas.H, H_nominal)
    if abs(off) > RANGE_WARN_DB:
        out.append(Finding(f"the measured magnitude lies {off:+.0f} dB from the nominal model (median over the band): "
                           "check its unit (m/A?), the actuator and the gain", "warning"))
    phase = meas.columns.get("phase")
    if phase is None:
        return out
    name, unit = phase
    p = meas.raw[name]
    given = _phase_error_deg(meas.H, H_nominal)
    if unit == "deg" and np.all(np.abs(p) <= np.pi) and np.ptp(p) > 0.2:
        alt = _phase_error_deg(_with_phase(meas, p), H_nominal)
        if given > PHASE_WARN_DEG and alt < 0.5 * given:
            out.append(Finding(f"column {name!r} looks like radians: every |value| <= pi, and its median phase error "
                               f"against the nominal model is {given:.3g} deg read as degrees, {alt:.3g} deg read as "
                               "radians; if it holds radians, name it phase_rad", "warning"))
        else:
            out.append(Finding(f"column {name!r}: every |value| <= pi, but it agrees with the nominal model better as "
                               f"degrees (median phase error {given:.3g} deg; {alt:.3g} deg as radians)", "info"))
    elif unit == "rad" and np.max(np.abs(p)) > 4 * np.pi:
        alt = _phase_error_deg(_with_phase(meas, np.radians(p)), H_nominal)
        if given > PHASE_WARN_DEG and alt < 0.5 * given:
            out.append(Finding(f"column {name!r} looks like degrees: values up to {np.max(np.abs(p)):.4g}, and its "
                               f"median phase error against the nominal model is {given:.3g} deg read as radians, "
                               f"{alt:.3g} deg read as degrees; if it holds degrees, name it phase_deg", "warning"))
    return out


def _phase_error_deg(H, H_ref) -> float:
    """Median of the wrapped phase difference (deg): robust to a notch the model places elsewhere."""
    return float(np.median(np.abs(np.degrees(np.angle(np.asarray(H) / np.asarray(H_ref))))))


def _rms(r) -> float:
    return float(np.sqrt(np.mean(r * r)))


def _with_phase(meas, phase_rad):
    return np.abs(meas.H) * np.exp(1j * phase_rad)


def _worse(fit) -> bool:
    """The fit's residual above the nominal model's (beyond rounding: exact data give both ~0)."""
    n2 = 2 * fit.n
    return fit.cost > fit.cost_nominal * (1 + 1e-6) + n2 * EXACT_RMS ** 2


def _interval_text(fit, name) -> str:
    """``"4.2e+07 N/m +- 0.0088 %"`` (narrow) or ``"1.3e+07 N m/rad (95 %: 9.1e+06 .. 1.9e+07)"``."""
    v, (lo, hi) = fit.values[name], fit.ci95[name]
    unit = "" if fit.units.get(name) in ("1", None) else " " + fit.units[name]
    if not np.isfinite(lo):
        return f"{v:.4g}{unit} (undetermined)"
    if hi < 1.2 * lo:
        return f"{v:.4g}{unit} +- {50 * (hi - lo) / v:.2g} % (95 %)"
    return f"{v:.4g}{unit} (95 %: {lo:.4g} .. {hi:.4g})"


def assess(fit, target, notes=()) -> Assessment:
    """The verdict of ``fit`` (a :class:`verification.correlate.Fit` of ``target``), with the
    reader's ``notes`` as info findings (module docstring)."""
    exact = fit.rms_residual < EXACT_RMS
    ratio = 0.0 if exact else fit.rms_residual / fit.noise_rms
    worse = _worse(fit)
    checks = [bound_check("FIT", "RMS residual against the noise of the data", "1", ratio, "ratio", RATIO_OK,
                          "noise estimate (second differences)", "fitted model", reference=fit.noise_rms,
                          value=fit.rms_residual,
                          note=("exact fit: data without noise" if exact else "" if ratio <= RATIO_OK else
                                f"above {RATIO_OK:g}: a systematic misfit, the model does not describe the data")),
              flag_check("FIT", "fit no worse than the nominal model", not worse,
                         f"nominal RMS {fit.rms_nominal:.4g}", f"fitted RMS {fit.rms_residual:.4g}",
                         note="the fit did not find the nominal model's minimum: a local minimum or a range "
                              "that excludes the nominal values" if worse else "")]
    findings = [Finding(str(n), "info") for n in notes]
    for name in fit.names:
        p = target.parameters[name]
        unit = "" if p.unit == "1" else f" {p.unit}"
        ok = name not in fit.undetermined
        checks.append(flag_check("FIT", f"{name} determined by the data", ok, "Jacobian", "least squares",
                                 note="" if ok else "the response does not change with it in this band (or with "
                                                    "another parameter in the same way): fit fewer parameters or "
                                                    "widen the band"))
        side = fit.at_bound.get(name)
        checks.append(flag_check("FIT", f"{name} inside its search range {p.low:.4g} .. {p.high:.4g}{unit}",
                                 side is None, "search range", "least squares",
                                 note="" if side is None else f"at the {side} bound: the data ask for a value "
                                                              "outside the range; the model or the data's units "
                                                              "may be wrong"))
        if side is not None:
            findings.append(Finding(f"{name} = {fit.values[name]:.4g}{unit} is at the {side} bound of its search "
                                    f"range {p.low:.4g} .. {p.high:.4g}: the data ask for a value outside it", "warning"))
        lo, hi = fit.ci95[name]
        if ok and not (hi > lo * (1 + 1e-6)):
            findings.append(Finding(f"{name}: the 95 % interval has zero width ({lo:.6g} .. {hi:.6g}) because the "
                                    f"residual is {fit.rms_residual:.2g}: data without noise (generated by a model?); "
                                    "an interval from the residual means nothing here", "warning"))
        if ok and hi > WIDE_FACTOR * lo > 0:
            findings.append(Finding(f"{name} is poorly determined: its 95 % interval {lo:.4g} .. {hi:.4g}{unit} spans "
                                    f"a factor {hi / lo:.3g}; the data in this band hardly depend on it", "warning"))
        if not ok:
            findings.append(Finding(f"{name} is not determined by the data: its interval is undefined", "warning"))
    if not checks[1].passed:
        findings.append(Finding(f"the fit (RMS {fit.rms_residual:.4g}) is worse than the nominal model "
                                f"(RMS {fit.rms_nominal:.4g})", "warning"))
    return _verdict(fit, checks, findings, ratio, exact)


def _verdict(fit, checks, findings, ratio, exact) -> Assessment:
    failed = [c for c in checks if not c.passed]
    n_warn = sum(f.severity == "warning" for f in findings)
    if failed:
        why = []
        if not checks[0].passed:
            why.append("SYSTEMATIC MISFIT")
        if any(c.quantity.endswith("determined by the data") for c in failed):
            why.append("PARAMETERS NOT DETERMINED")
        if any("inside its search range" in c.quantity for c in failed):
            why.append("PARAMETERS AT A BOUND")
        if not checks[1].passed:
            why.append("WORSE THAN NOMINAL")
        cls, text = "fail", ", ".join(why)
    elif exact:
        cls, text = "critical", "EXACT FIT (NOISE-FREE DATA): INTERVALS MEANINGLESS"
    else:
        cls, text = ("critical", f"FIT WITHIN THE NOISE, {n_warn} WARNING{'S' if n_warn != 1 else ''}") if n_warn \
            else ("pass", "FIT WITHIN THE NOISE")
    params = "; ".join(f"{n} = {_interval_text(fit, n)}" for n in fit.names)
    line = (f"RMS residual {fit.rms_residual:.3g} = {ratio:.2f} x the noise estimate {fit.noise_rms:.3g} "
            f"(nominal model {fit.rms_nominal:.3g}; {fit.n} frequencies); {params}")
    return Assessment(cls, text, line, checks, findings)
