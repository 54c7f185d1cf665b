"""Correlation with measured transfer functions: read, overlay, fit chosen parameters.

Measured data: the piston transfer ``x_a / i_c`` of one actuator, read with its stated units by
:mod:`verification.measured` (CSV with ``freq_hz`` and ``magnitude`` (m/A, or a stated unit),
``magnitude_db`` or ``real``/``imag``, and ``phase_deg``/``phase_rad``; UFF type 58 with its unit
labels).

Simplex cases (``kind = "simplex"``, paper Section 2): the model is the closed-form state space of
:func:`masv.simplex.simplex_matrices` with the fitted load parameters (:func:`simplex_parameters`):
``K_L`` (N/m) or ``K_L_scale`` (the case's ``K_L`` times the factor), ``J_n`` (kg m^2) and
``gimbal_damping``, added to the load's ``D_n`` (N m s/rad).

FEM cases: MASV of the case with the fitted parameters applied (:func:`apply`):

* ``K_L_scale``: the structure's stiffness times the factor, so its load stiffness ``K_L`` too:
  with the mass unchanged the mass-normalised modes are unchanged, the elastic frequencies scale
  by ``sqrt(s)`` and the residual flexibilities by ``1/s`` (exact for a uniform scale; the rigid
  gimbal modes, below ``rigid_tol_hz``, keep theirs);
* ``bearing_stiffness``: a gimbal-bearing spring ``K_b`` (N m/rad) between the gimbal block and
  the engine, modelled as Exudyn's topology (:func:`multibody.nonlinear.gimbal_host`): the gimbal
  block node :func:`verification.describing_model.with_block`, the actuators on the block, the
  gimbal spring ``K_n``/``D_n`` between the structure and the engine, past the block.  Block
  inertia ``J_b`` and the bearing's own damper ``D_b`` are the hardware's ``[nonlinear.bearing]``
  when it has one (and its ``K_b`` is the nominal value when ``bearing_stiffness`` is not fitted);
  without one, ``D_b = 0`` and ``J_b = K_b / (2 pi BLOCK_HZ)^2`` (:data:`BLOCK_HZ`), the block mode
  far above any measured band, static at every cutoff below it, where the response does not depend
  on ``J_b`` at all (the static condensation eliminates a massless block).  Where the node does not
  hold in MASV (:func:`verification.describing_model.block_node_holds` False: an undamped case
  whose block mode is static, so a damper on it would be lost), the quasi-static form
  :func:`verification.describing_model.with_bearing` (``R_res += A^T A / K_b``, its ``c -> 0``
  static limit, exact without dampers on the block) is used and :attr:`Fit.bearing_model` says so;
* ``gimbal_damping``: an equivalent viscous damper ``c`` (N m s/rad) on both gimbal axes, what
  friction becomes at one amplitude (``4 T_c / (pi theta w)``).  It sits where Exudyn's friction
  sits (:func:`multibody.nonlinear.add_gimbal_friction` acts between the structure and the host
  that :func:`~multibody.nonlinear.gimbal_host` returns): on the gimbal block with a bearing (the
  engine then sees the Maxwell element ``Z_b Z_f / (Z_b + Z_f)``), on the engine without one (the
  block is the engine, ``K_b -> inf``) or in the quasi-static form (the old placement).  The
  hardware's own ``D_n`` stays on the engine either way.

The hardware's other ``[nonlinear]`` elements (friction, deadband, load spring) are amplitude
dependent and not applied: a measured transfer function is at one amplitude, and friction's
equivalent at it is what ``gimbal_damping`` fits.

Fit: ``scipy.optimize.least_squares`` on the relative complex error ``(H_model - H_meas) / |H_meas|``
(real and imaginary parts; smooth through the notch, where a log-phase residual jumps by 2 pi), in
log-parameters within each :class:`Parameter`'s search range (positive by construction), from
the best point of a coarse grid that includes the nominal start.
Confidence intervals from the Jacobian at the solution: ``cov = s^2 (J^T J)^-1`` with
``s^2 = |r|^2 / (m - p)`` (``m = 2 n`` residuals of ``n`` frequencies), 95 % intervals
``x +- t_{0.975, m-p} sqrt(diag cov)`` (in log space, mapped back), valid for independent
residuals of equal variance near a well-posed minimum.  A parameter whose Jacobian column vanishes
(or all of them, when the columns are dependent) is undetermined: its interval is NaN, never the
zero width the pseudo-inverse would give.  :mod:`verification.correlate_quality` judges the fit.
"""
from __future__ import annotations

import dataclasses
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from scipy import stats
from scipy.optimize import least_squares

from masv import signals as sig
from masv.frequency import frequency_response
from masv.validation import ValidationError

from .formulations import build_masv_model
from .measured import Measured, read_csv, read_measured, read_uff, write_uff  # noqa: F401 (the readers)


@dataclass(frozen=True)
class Parameter:
    """A fitted parameter: its unit, the start of the fit and the search range ``low .. high``
    (the fit is bounded to it, in log space: every parameter is positive)."""

    name: str
    unit: str
    start: float
    low: float
    high: float
    meaning: str


#: FEM cases: ``K_L_scale``, ``bearing_stiffness``, ``gimbal_damping`` (module docstring).
FEM_PARAMETERS = {p.name: p for p in (
    Parameter("K_L_scale", "1", 1.0, 0.2, 5.0, "the structure's stiffness (and so K_L) times this factor"),
    Parameter("bearing_stiffness", "N m/rad", 1e9, 1e5, 1e11, "gimbal-bearing spring K_b"),
    Parameter("gimbal_damping", "N m s/rad", 1e3, 1e-1, 1e7, "equivalent viscous damper on both gimbal axes"))}
PARAMETERS = {n: p.start for n, p in FEM_PARAMETERS.items()}          # name -> initial guess
#: Search range of each parameter (the fit is bounded to it; the start is the best point of a
#: coarse log grid, one parameter at a time: the notch makes the residual multimodal).
RANGES = {n: (p.low, p.high) for n, p in FEM_PARAMETERS.items()}


def simplex_parameters(load) -> dict:
    """The parameters a simplex case can fit (module docstring), ranges around the case's values."""
    c = max(load.D_n, 1e3)
    return {p.name: p for p in (
        Parameter("K_L", "N/m", load.K_L, 0.2 * load.K_L, 5.0 * load.K_L, "load spring K_L (Eq. 1)"),
        Parameter("K_L_scale", "1", 1.0, 0.2, 5.0, "the case's K_L times this factor"),
        Parameter("J_n", "kg m^2", load.J_n, 0.2 * load.J_n, 5.0 * load.J_n, "engine inertia about the gimbal"),
        Parameter("gimbal_damping", "N m s/rad", c, 1e-1, 1e7, "viscous gimbal damper added to D_n (Eq. 8)"))}


def parse_fit(text: str, parameters: dict | None = None) -> tuple:
    """The comma-separated ``--fit`` names, each one of ``parameters`` (default: the FEM ones)."""
    parameters = FEM_PARAMETERS if parameters is None else parameters
    names = tuple(n.strip() for n in str(text).split(",") if n.strip())
    bad = [n for n in names if n not in parameters]
    if not names or bad or len(set(names)) != len(names):
        why = "; ".join(f"unknown {b!r}{_did_you_mean(b, parameters)}" for b in bad) + "; " if bad else \
            ("repeated names; " if names else "")
        raise ValidationError("--fit", f"{why}expected a comma-separated subset of {sorted(parameters)}, got {text!r}")
    if {"K_L", "K_L_scale"} <= set(names):
        raise ValidationError("--fit", "K_L and K_L_scale are the same parameter; fit one of them")
    return names


def _did_you_mean(name: str, parameters) -> str:
    import difflib

    low = {n.lower(): n for n in parameters}
    close = difflib.get_close_matches(name.lower(), list(low), n=1, cutoff=0.6)
    return f" (did you mean {low[close[0]]!r}?)" if close else ""


@dataclass(frozen=True)
class Target:
    """What is fitted: the model's ``x_a / i_c`` (m/A) of one actuator at frequencies (Hz) as a
    function of the parameter values, and the parameters it accepts."""

    kind: str
    actuator: str
    parameters: dict
    response: Callable = field(repr=False)
    bearing_model: Callable = field(repr=False, default=lambda values: None)


def fem_target(modal, hardware, settings, actuator: str) -> Target:
    return Target("fem", actuator, FEM_PARAMETERS,
                  lambda f, v: model_response(modal, hardware, settings, actuator, f, v),
                  lambda v: bearing_model(modal, hardware, settings, v))


def simplex_target(actuator_params, load) -> Target:
    return Target("simplex", "A1", simplex_parameters(load), lambda f, v: simplex_response(actuator_params, load, f, v))


def simplex_load(load, values: dict):
    """``load`` with the simplex ``values`` (module docstring) applied."""
    K_L = values.get("K_L", load.K_L * values.get("K_L_scale", 1.0))
    return dataclasses.replace(load, K_L=float(K_L), J_n=float(values.get("J_n", load.J_n)),
                               D_n=float(load.D_n + values.get("gimbal_damping", 0.0)))


def simplex_response(actuator_params, load, freq_hz, values: dict) -> np.ndarray:
    """``x_a / i_c`` (m/A) of the simplex model (paper Eqs. 21-23) with ``values`` applied."""
    from masv.simplex import simplex_matrices

    A, b, C = simplex_matrices(actuator_params, simplex_load(load, values))
    s = 2j * np.pi * np.asarray(freq_hz, float)
    X = np.linalg.solve(s[:, None, None] * np.eye(A.shape[0]) - A, np.broadcast_to(b, (s.size, *b.shape)))
    return (C[1] @ X)[:, 0]


#: Block frequency (Hz) of the default gimbal block when the hardware has no ``[nonlinear.bearing]``:
#: ``J_b = K_b / (2 pi BLOCK_HZ)^2`` (module docstring), far above any measured band and any cutoff.
BLOCK_HZ = 1.0e5

#: :attr:`Fit.bearing_model` values.
NODE, QUASI_STATIC = "gimbal block node", "quasi-static (R_res += A^T A / K_b; damper on the engine)"


def bearing_of(hardware, K_b: float):
    """The bearing with stiffness ``K_b``: the hardware's block inertia, mass and ``D_b`` when it has
    a ``[nonlinear.bearing]``, else the default block (module docstring)."""
    from fem_models.hardware.nonlinear import BearingElasticity

    b = hardware.nonlinear.bearing
    if b is not None:
        return dataclasses.replace(b, stiffness=float(K_b))
    return BearingElasticity(float(K_b), block_mass=1.0, block_inertia=float(K_b) / (2 * np.pi * BLOCK_HZ) ** 2)


def _with_fitted_bearing(hardware, values: dict):
    """``hardware`` with the bearing :func:`apply` models for ``values`` (the fitted ``K_b``, else the
    hardware's own), or None when there is none."""
    b = hardware.nonlinear.bearing
    Kb = values.get("bearing_stiffness", None if b is None else b.stiffness)
    if Kb is None:
        return None
    return dataclasses.replace(hardware, nonlinear=dataclasses.replace(hardware.nonlinear, bearing=bearing_of(hardware, Kb)))


def bearing_model(modal, hardware, settings, values: dict) -> str | None:
    """How :func:`apply` models the bearing for ``values``: :data:`NODE`, :data:`QUASI_STATIC` or None
    (no bearing)."""
    from .describing_model import block_node_holds

    hw = _with_fitted_bearing(hardware, values)
    if hw is None:
        return None
    return NODE if block_node_holds(modal, hw, settings) else QUASI_STATIC


def apply(modal, hardware, settings, values: dict):
    """The MASV model with ``values`` (module docstring) applied."""
    from .describing_model import with_bearing, with_block
    from .formulations import static_damping_of

    scale = values.get("K_L_scale", 1.0)
    if scale != 1.0:
        elastic = modal.omega >= 2 * np.pi * modal.rigid_tol_hz
        omega = np.where(elastic, modal.omega * np.sqrt(scale), modal.omega)
        modal = dataclasses.replace(modal, omega=omega,
                                    R_res=None if modal.R_res is None else modal.R_res / scale,
                                    S_res=None if modal.S_res is None else modal.S_res / scale)
    c = values.get("gimbal_damping")
    form = bearing_model(modal, hardware, settings, values)
    condensation = None
    if form is not None:
        hw = _with_fitted_bearing(hardware, values)
        if form == NODE:
            beta = static_damping_of(modal, settings)
            modal = with_block(modal, hw, 0.0 if c is None else float(c), beta)
            if beta is not None:
                condensation = "loaded"        # the block's dampers on its static mode (describing_model)
            c = None                           # on the block, not the engine
        else:
            modal = with_bearing(modal, hw, hw.nonlinear.bearing.stiffness)
    if c is not None:
        modal = dataclasses.replace(modal, engines=tuple(
            dataclasses.replace(e, D_n=e.D_n + c * (np.asarray(e.axes) @ np.asarray(e.axes).T)) for e in modal.engines))
    return build_masv_model(modal, hardware, settings, condensation=condensation)


def model_response(modal, hardware, settings, actuator: str, freq_hz, values: dict) -> np.ndarray:
    m = apply(modal, hardware, settings, values)
    return frequency_response(m, freq_hz, [sig.command(actuator)], [sig.actuator_signal("x_a", actuator)])[:, 0, 0]


@dataclass(frozen=True)
class Fit:
    """A least-squares fit (:func:`fit_target`).

    ``ci95``: name -> (low, high), ``(nan, nan)`` for a parameter in ``undetermined`` (the data do
    not constrain it: its Jacobian column vanishes, or the columns are dependent).
    ``rms_residual``: the RMS of the real and imaginary parts of the relative complex error at the
    solution, ``sqrt(|r|^2 / (2 n - p))``; ``rms_nominal`` the same of the model before the fit
    (same denominator, so that the two compare as the costs do); ``noise_rms`` the noise of the data estimated from the residual's second
    differences over frequency (:func:`noise_estimate`).  ``n``: the number of frequencies.
    ``at_bound``: name -> "lower"/"upper" for a value at the edge of its search range."""

    names: tuple
    values: dict
    ci95: dict
    rms_residual: float
    n: int
    H_model: np.ndarray
    bearing_model: str | None = None    # NODE, QUASI_STATIC or None (:func:`bearing_model`)
    units: dict = field(default_factory=dict)
    at_bound: dict = field(default_factory=dict)
    undetermined: tuple = ()
    rms_nominal: float = float("nan")
    noise_rms: float = float("nan")
    cost_nominal: float = float("nan")
    cost: float = float("nan")


def relative_residual(H, meas: Measured) -> np.ndarray:
    """The relative complex error ``(H - H_meas) / |H_meas|`` as ``[real parts, imaginary parts]``
    (smooth through the notch, where a log-phase residual jumps by 2 pi)."""
    r = (np.asarray(H) - meas.H) / np.abs(meas.H)
    return np.concatenate([r.real, r.imag])


def noise_estimate(r: np.ndarray) -> float:
    """The standard deviation of white noise in a residual ``[real, imag]`` (:func:`relative_residual`)
    from its second differences ``d_k = r_k - (r_{k-1} + r_{k+1}) / 2`` (variance ``1.5 s^2`` for
    independent errors of variance ``s^2``; a smooth model error mostly cancels).  NaN below 5
    frequencies."""
    n = r.size // 2
    if n < 5:
        return float("nan")
    d = np.concatenate([x[1:-1] - 0.5 * (x[:-2] + x[2:]) for x in (r[:n], r[n:])])
    return float(np.sqrt(np.mean(d * d) / 1.5))


def fit(modal, hardware, settings, actuator: str, meas: Measured, names, x0: dict | None = None) -> Fit:
    """Least-squares fit of ``names`` (module docstring) of a FEM case to ``meas``, with 95 % intervals."""
    return fit_target(fem_target(modal, hardware, settings, actuator), meas, names, x0)


def _start(resid, p0, lo, hi, names):
    """The best point of a coarse log grid (and the start itself), one parameter at a time."""
    p0 = p0.copy()
    best = float(np.sum(resid(p0) ** 2))
    for k in range(len(names)):
        for g in np.linspace(lo[k], hi[k], 13):
            p = p0.copy()
            p[k] = g
            c = float(np.sum(resid(p) ** 2))
            if c < best:
                best, p0 = c, p
    return p0


#: A log-space half width beyond this (an interval spanning a factor e^40 ~ 2e17) is no interval.
MAX_LOG_HALF = 20.0


def _intervals(J, x, s2: float, dof: int, names):
    """95 % intervals (module docstring) and the names the data leave undetermined: a vanishing
    Jacobian column, dependent columns (all then), or a half width beyond :data:`MAX_LOG_HALF`."""
    k = len(names)
    norms = np.linalg.norm(J, axis=0)
    undetermined = {nm for nm, c in zip(names, norms) if not c > 1e-9 * max(1.0, float(norms.max()))}
    det = [i for i, nm in enumerate(names) if nm not in undetermined]
    var = np.full(k, np.nan)
    if det:
        Jd = J[:, det]
        sv = np.linalg.svd(Jd, compute_uv=False)
        if sv[-1] > 1e-10 * sv[0]:
            var[det] = s2 * np.diag(np.linalg.pinv(Jd.T @ Jd))
        else:
            undetermined = set(names)
    half = stats.t.ppf(0.975, dof) * np.sqrt(np.abs(var))
    ci = {}
    for nm, xi, h in zip(names, x, half):
        if nm in undetermined or not h <= MAX_LOG_HALF:
            undetermined.add(nm)
            ci[nm] = (float("nan"), float("nan"))
        else:
            ci[nm] = (float(np.exp(xi - h)), float(np.exp(xi + h)))
    return ci, tuple(n for n in names if n in undetermined)


def fit_target(target: Target, meas: Measured, names, x0: dict | None = None) -> Fit:
    """Least-squares fit of ``names`` of ``target`` to ``meas`` (module docstring), with 95 %
    intervals, the parameters the data leave undetermined and those at a bound of their range."""
    names = tuple(names)
    par = [target.parameters[n] for n in names]
    start = {**{p.name: p.start for p in par}, **(x0 or {})}
    lo, hi = np.log([p.low for p in par]), np.log([p.high for p in par])
    p0 = np.clip(np.log([start[n] for n in names]), lo, hi)

    def resid(p):
        return relative_residual(target.response(meas.freq_hz, dict(zip(names, np.exp(p)))), meas)

    if x0 is None or not set(names) <= set(x0):
        p0 = _start(resid, p0, lo, hi, names)
    sol = least_squares(resid, np.clip(p0, lo + 1e-9, hi - 1e-9), bounds=(lo, hi), x_scale=1.0, diff_step=1e-6)
    dof = max(sol.fun.size - len(names), 1)
    cost = float(sol.fun @ sol.fun)
    s2 = cost / dof
    vals = {nm: float(np.exp(x)) for nm, x in zip(names, sol.x)}
    ci, undetermined = _intervals(np.asarray(sol.jac, float), sol.x, s2, dof, names)
    at_bound = {nm: ("lower" if x - a < 1e-4 else "upper") for nm, x, a, b in zip(names, sol.x, lo, hi)
                if x - a < 1e-4 or b - x < 1e-4}
    H = target.response(meas.freq_hz, vals)
    r_nom = relative_residual(target.response(meas.freq_hz, {}), meas)
    c_nom = float(r_nom @ r_nom)
    return Fit(names, vals, ci, float(np.sqrt(s2)), meas.freq_hz.size, H, target.bearing_model(vals),
               {p.name: p.unit for p in par}, at_bound, undetermined, float(np.sqrt(c_nom / dof)),
               noise_estimate(sol.fun), c_nom, cost)


def figure(meas: Measured, H_nominal: np.ndarray, result: Fit, title: str = ""):
    """Measured against the nominal and the fitted model (magnitude, phase) with the residual."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(7, 7), layout="constrained")
    ax_m, ax_p, ax_r = fig.subplots(3, 1, sharex=True)
    f = meas.freq_hz
    for H, lab, sty in ((meas.H, "measured", "k."), (H_nominal, "model, nominal", "C0--"), (result.H_model, "model, fitted", "C1-")):
        ax_m.loglog(f, np.abs(H), sty, label=lab, ms=3)
        ax_p.semilogx(f, np.degrees(np.angle(H)), sty, ms=3)
    with np.errstate(divide="ignore"):
        ax_r.semilogx(f, 20 * np.log10(np.abs(result.H_model / meas.H)), "C1-", label="fitted / measured, dB")
        ax_r.semilogx(f, 20 * np.log10(np.abs(H_nominal / meas.H)), "C0--", label="nominal / measured, dB")
    ax_m.set_ylabel("|x_a / i_c|, m/A")
    ax_p.set_ylabel("phase, deg")
    ax_r.set_ylabel("residual, dB")
    ax_r.set_xlabel("frequency, Hz")
    ax_m.legend(fontsize=8)
    ax_r.legend(fontsize=8)
    ax_m.set_title(title)
    from masv.plots import captioned

    return captioned(fig, "Correlation: the measured stroke per command x_a/i_c (dots) against the model with its "
                          "nominal parameters (dashed) and with the fitted ones (solid), magnitude and phase; bottom: "
                          "the magnitude of the model over the measurement in dB (the verdict judges the RMS relative "
                          "error of the complex response against the noise estimate)")
