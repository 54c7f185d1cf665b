"""Correlation with measured transfer functions: read, overlay, fit chosen parameters.

Measured data: the piston transfer ``x_a / i_c`` (m/A) of one actuator, from

* CSV with a header row naming the columns: ``freq_hz`` and either ``magnitude`` (linear, m/A)
  and ``phase_deg``, or ``real`` and ``imag``;
* UFF (universal file) dataset type 58 through ``pyuff`` (the first type-58 set; abscissa Hz).

Model: MASV of the case with the fitted parameters applied (:func:`apply`):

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
log-parameters within :data:`RANGES` (positive by construction).
Confidence intervals from the Jacobian at the solution: ``cov = s^2 (J^T J)^-1`` with
``s^2 = |r|^2 / (n - p)``, 95 % intervals ``x +- t_{0.975, n-p} sqrt(diag cov)`` (in log space,
mapped back), valid for independent residuals of equal variance near a well-posed minimum.
"""
from __future__ import annotations

import csv
import dataclasses
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy import stats
from scipy.optimize import least_squares

from masv import signals as sig
from masv.frequency import frequency_response
from masv.validation import ValidationError

from .formulations import build_masv_model

PARAMETERS = {"K_L_scale": 1.0, "bearing_stiffness": 1e9, "gimbal_damping": 1e3}   # name -> initial guess
#: Search range of each parameter (the fit is bounded to it; the start is the best point of a
#: coarse log grid, one parameter at a time: the notch makes the residual multimodal).
RANGES = {"K_L_scale": (0.2, 5.0), "bearing_stiffness": (1e5, 1e11), "gimbal_damping": (1e-1, 1e7)}


@dataclass(frozen=True)
class Measured:
    freq_hz: np.ndarray
    H: np.ndarray
    source: str = ""


def read_csv(path) -> Measured:
    """CSV with ``freq_hz`` and ``magnitude`` + ``phase_deg`` or ``real`` + ``imag`` (module docstring)."""
    path = Path(path)
    with open(path, newline="") as fh:
        rows = list(csv.DictReader(fh))
    if not rows:
        raise ValidationError(f"{path}", "expected a header row and at least 3 data rows")
    cols = set(rows[0])
    if "freq_hz" not in cols:
        raise ValidationError(f"{path}:freq_hz", f"missing column; have {sorted(cols)}")

    def col(name):
        try:
            return np.array([float(r[name]) for r in rows])
        except (TypeError, ValueError) as exc:
            raise ValidationError(f"{path}:{name}", f"expected numbers in every row ({exc})") from exc

    f = col("freq_hz")
    if {"magnitude", "phase_deg"} <= cols:
        H = col("magnitude") * np.exp(1j * np.radians(col("phase_deg")))
    elif {"real", "imag"} <= cols:
        H = col("real") + 1j * col("imag")
    else:
        raise ValidationError(f"{path}:columns", "expected magnitude + phase_deg or real + imag columns")
    return _checked(Measured(f, H, str(path)))


def read_uff(path) -> Measured:
    """The first type-58 dataset of a universal file (``pyuff``)."""
    import pyuff

    path = Path(path)
    try:
        sets = pyuff.UFF(str(path)).read_sets()
    except Exception as exc:  # pyuff raises bare exceptions on malformed files
        raise ValidationError(f"{path}", f"not a readable universal file ({exc})") from exc
    sets = sets if isinstance(sets, list) else [sets]
    for s in sets:
        if s.get("type") == 58:
            return _checked(Measured(np.asarray(s["x"], float), np.asarray(s["data"], complex), str(path)))
    raise ValidationError(f"{path}", "no type-58 dataset")


def write_uff(path, m: Measured) -> None:
    """Write ``m`` as one UFF type-58 frequency-response set (complex, abscissa Hz)."""
    import pyuff

    ds = pyuff.prepare_58(binary=0, func_type=4, rsp_node=1, rsp_dir=1, ref_node=1, ref_dir=1, data=np.asarray(m.H, complex),
                          x=np.asarray(m.freq_hz, float), id1="x_a / i_c", abscissa_spec_data_type=18,
                          ordinate_spec_data_type=8, orddenom_spec_data_type=0, ord_data_type=6, abscissa_spacing=0,
                          abscissa_axis_units_lab="Hz", ordinate_axis_units_lab="m", orddenom_axis_units_lab="A")
    pyuff.UFF(str(path)).write_sets([ds], mode="overwrite")


def read_measured(path) -> Measured:
    p = Path(path)
    if not p.is_file():
        raise ValidationError("measured", f"no such file {p}")
    return read_uff(p) if p.suffix.lower() in (".uff", ".unv") else read_csv(p)


def _checked(m: Measured) -> Measured:
    if m.freq_hz.size < 3 or np.any(~np.isfinite(m.freq_hz)) or np.any(m.freq_hz <= 0) or np.any(np.diff(m.freq_hz) <= 0):
        raise ValidationError(f"{m.source}:freq_hz", "expected >= 3 positive, increasing frequencies")
    if np.any(~np.isfinite(m.H)) or np.any(m.H == 0):
        raise ValidationError(f"{m.source}:H", "expected finite, non-zero transfer values")
    return m


def parse_fit(text: str) -> tuple:
    names = tuple(n.strip() for n in text.split(",") if n.strip())
    bad = [n for n in names if n not in PARAMETERS]
    if not names or bad or len(set(names)) != len(names):
        raise ValidationError("fit", f"expected a comma-separated subset of {sorted(PARAMETERS)}, got {text!r}")
    return names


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
    names: tuple
    values: dict
    ci95: dict           # name -> (low, high)
    rms_residual: float  # of the relative complex error
    n: int
    H_model: np.ndarray
    bearing_model: str | None = None    # NODE, QUASI_STATIC or None (:func:`bearing_model`)


def fit(modal, hardware, settings, actuator: str, meas: Measured, names, x0: dict | None = None) -> Fit:
    """Least-squares fit of ``names`` (module docstring) to ``meas``, with 95 % intervals."""
    names = tuple(names)
    start = {**PARAMETERS, **(x0 or {})}
    p0 = np.log([start[n] for n in names])

    def resid(p):
        H = model_response(modal, hardware, settings, actuator, meas.freq_hz, dict(zip(names, np.exp(p))))
        r = (H - meas.H) / np.abs(meas.H)     # relative complex error: smooth through the notch
        return np.concatenate([r.real, r.imag])

    lo = np.log([RANGES[n][0] for n in names])
    hi = np.log([RANGES[n][1] for n in names])
    if x0 is None or not set(names) <= set(x0 or {}):
        for k_ in range(len(names)):                 # coarse grid start, one parameter at a time
            grid = np.linspace(lo[k_], hi[k_], 13)
            cost = []
            for g in grid:
                p = p0.copy()
                p[k_] = g
                cost.append(float(np.sum(resid(p) ** 2)))
            p0[k_] = grid[int(np.argmin(cost))]
    sol = least_squares(resid, np.clip(p0, lo + 1e-9, hi - 1e-9), bounds=(lo, hi), x_scale=1.0, diff_step=1e-6)
    n, k = sol.fun.size, len(names)
    dof = max(n - k, 1)
    s2 = float(sol.fun @ sol.fun) / dof
    cov = s2 * np.linalg.pinv(sol.jac.T @ sol.jac)
    half = stats.t.ppf(0.975, dof) * np.sqrt(np.diag(cov))
    vals = dict(zip(names, np.exp(sol.x)))
    ci = {nm: (float(np.exp(x - h)), float(np.exp(x + h))) for nm, x, h in zip(names, sol.x, half)}
    H = model_response(modal, hardware, settings, actuator, meas.freq_hz, vals)
    return Fit(names, {k_: float(v) for k_, v in vals.items()}, ci, float(np.sqrt(s2)), n, H,
               bearing_model(modal, hardware, settings, vals))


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
    return fig
