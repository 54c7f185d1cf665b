"""The simplex actuator case: configuration file and summary (paper Section 2)."""
from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np

from masv.analysis import closed_loop_eigenvalues, loop_break_margins, piston_antiresonance_hz
from masv.model import build_masv
from masv.params import ActuatorParams, RigidLoad, actuator_preset, rs25_reference, total_stiffness
from masv.simplex import (load_resonance_frequency_hz, pendulum_frequency_hz, simplex_modal_data,
                          simplex_model)
from masv.files import read_toml
from masv.validation import ValidationError, check_keys, toml_number, toml_string, within

#: A load mode with less damping than this is reported as barely damped.
MIN_LOAD_MODE_DAMPING = 0.05


def simplex_from_dict(data: dict, where: str = "simplex") -> tuple[ActuatorParams, RigidLoad]:
    """``{"actuator": {preset = "rs25", ...overrides} | {all fields}, "load": {J_n, R, K_L, K_n, D_n}}``."""
    check_keys(where, data, {"actuator", "load", "name", "description"})
    act_ref, load_ref = rs25_reference()
    w = f"{where}.actuator"
    a = data.get("actuator", {"preset": "rs25"})
    check_keys(w, a, {"preset"} | _fields(ActuatorParams))
    a = {k: (v if k == "preset" else toml_number(f"{w}.{k}", v)) for k, v in a.items()}
    if "preset" in a:
        preset = toml_string(f"{w}.preset", a.pop("preset"))
        with within(w):
            actuator = actuator_preset(preset, **a) if a else actuator_preset(preset)
    else:
        with within(w):
            actuator = ActuatorParams.from_dict(a, where=w)
    w = f"{where}.load"
    ld = data.get("load", {})
    check_keys(w, ld, _fields(RigidLoad))
    ld = {k: toml_number(f"{w}.{k}", v) for k, v in ld.items()}
    with within(w):
        load = load_ref.replace(**ld) if ld else load_ref
    return actuator, load


def _fields(cls) -> set:
    return {f.name for f in dataclasses.fields(cls)}


def load_simplex_config(path) -> tuple[ActuatorParams, RigidLoad]:
    path = Path(path)
    data = read_toml(path)
    if "simplex" in data:
        data = data["simplex"]
    try:
        return simplex_from_dict(data)
    except ValidationError as exc:
        raise exc.in_file(path) from exc
    except (TypeError, ValueError) as exc:      # a malformed table the field checks did not name
        raise ValidationError(str(path), f"invalid simplex configuration ({type(exc).__name__}: {exc})") from exc


def simplex_summary(actuator: ActuatorParams, load: RigidLoad) -> dict:
    """Pendulum/load-resonance frequencies, closed-loop eigenvalues, antiresonance and margins."""
    model = build_masv(simplex_modal_data(load), actuator)
    ev = np.linalg.eigvals(simplex_model(actuator, load).A)
    eig = [e for e in closed_loop_eigenvalues(model)]
    unstable = [complex(z) for z in ev if z.real > 0]
    f_L = load_resonance_frequency_hz(load)
    # the load mode: the complex closed-loop pair nearest the load resonance below the servovalve
    cplx = [e for e in eig if abs(e.value.imag) > 0 and e.frequency_hz < 0.5 * actuator.omega_v / (2 * math.pi)]
    load_mode = min(cplx, key=lambda e: abs(e.frequency_hz - f_L), default=None)
    margins = loop_break_margins(model, 0)
    findings = []
    if unstable:
        findings.append(f"UNSTABLE: {len(unstable)} closed-loop eigenvalue(s) with positive real part")
    if load_mode is not None and load_mode.damping_ratio < MIN_LOAD_MODE_DAMPING:
        findings.append(f"load mode barely damped: zeta = {load_mode.damping_ratio:.3f} "
                        f"< {MIN_LOAD_MODE_DAMPING} at {load_mode.frequency_hz:.2f} Hz")
    return {
        "actuator": actuator.__dict__,
        "load": load.__dict__,
        "K_T": total_stiffness(load.K_L, actuator.K_ac),
        "pendulum_frequency_hz": pendulum_frequency_hz(actuator, load),
        "load_resonance_frequency_hz": f_L,
        "piston_antiresonance_hz": piston_antiresonance_hz(model, 0, band_hz=(0.2 * f_L, 4 * f_L)),
        "closed_loop_eigenvalues": [
            {"real": e.value.real, "imag": e.value.imag, "frequency_hz": e.frequency_hz,
             "damping_ratio": e.damping_ratio} for e in eig],
        "load_mode": None if load_mode is None else {"frequency_hz": load_mode.frequency_hz,
                                                      "damping_ratio": load_mode.damping_ratio},
        "loop_break_margins": margins.as_dict(),
        "stable": not unstable,
        "findings": findings,
    }


def format_simplex_summary(s: dict) -> str:
    lines = [
        "Simplex TVC actuator (paper Section 2)",
        f"  K_T = {s['K_T']:.4e} N/m",
        f"  pendulum frequency       f_p = {s['pendulum_frequency_hz']:.4f} Hz   (Eq. 9)",
        f"  load resonance frequency f_L = {s['load_resonance_frequency_hz']:.4f} Hz   (Eq. 10)",
        f"  piston antiresonance (|x_a/i_c| notch) = {s['piston_antiresonance_hz']:.4f} Hz",
        "  closed-loop eigenvalues:",
        "      real (1/s)      imag (rad/s)   freq (Hz)   damping",
    ]
    for e in s["closed_loop_eigenvalues"]:
        lines.append(f"    {e['real']:12.4f}  {e['imag']:14.4f}  {e['frequency_hz']:10.4f}  {e['damping_ratio']:8.4f}")
    m = s["loop_break_margins"]
    lines += [
        "  servo loop break (valve torque summing junction):",
        f"    gain margin  {m['gain_margin_db']:.2f} dB at {m['phase_crossover_hz']:.3f} Hz",
        f"    phase margin {m['phase_margin_deg']:.2f} deg at {m['gain_crossover_hz']:.3f} Hz",
        f"    phase crossings (Hz): {', '.join(f'{x:.3f}' for x in m['phase_crossings_hz'])}",
        f"    gain crossings (Hz):  {', '.join(f'{x:.3f}' for x in m['gain_crossings_hz'])}",
    ]
    lines.append("  findings: " + ("; ".join(s["findings"]) if s["findings"] else "none (stable, load mode damped)"))
    return "\n".join(lines)
