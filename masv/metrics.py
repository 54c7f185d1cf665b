"""Per-model metrics of a MASV model, the numbers a dispersion sweep records (SPEC 4.3).

For every actuator j: the servo loop-break gain and phase margins with their crossover frequencies
(paper Figure 5; the same margins as :func:`masv.analysis.loop_break_margins`, which ``masv margins``
calls) and the piston notch frequency of ``|x_a,j / i_c,j|`` (paper Section 2, Figure 7); for the model: the
``n_gimbal_modes`` pendulum (Eq. 9, actuators as springs) and load-resonance (Eq. 10, actuators rigid)
frequencies, the least damping ratio of the closed-loop eigenvalues below a frequency limit, the
largest real part of any eigenvalue and stability.

Cost (a sweep evaluates this thousands of times): every actuator's loop break comes from ONE
structured solve per frequency with all loops broken (:class:`masv.analysis.LoopBreaks`, the loop
at a time by a Schur complement) and every notch from one multi-input solve
(:func:`masv.analysis.piston_antiresonances_hz`); the frequency-independent part of each solve is
built once per model (``masv.frequency.prepare_port_response``), not once per root-search step;
the 4,000-point margin grid and the 800-point notch grid, which only bracket the crossings and
the notch, come from one checked eigendecomposition each, the crossings and the notch themselves
from the structured solve (so the values are the structured solve's).  On the core stage
(8 actuators, quick settings) that is 0.37 s instead of 4.3 s CPU per sample, with the margins
equal to 2e-12 deg / 3e-14 dB and the notches to 3e-12 Hz (``tests/test_sweep_metrics.py``
compares the formulations).

Units: Hz, dB, deg, 1 (damping ratio), 1/s (real part).  Functions compute; nothing is printed.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .analysis import (
    LoopBreaks,
    closed_loop_eigenvalues,
    load_resonance_modes,
    pendulum_modes,
    piston_antiresonances_hz,
    rigid_body_eigenvalues,
)
from .model import MasvModel

#: Piston-notch search band (Hz) and grid points (the verification baseline's values).
NOTCH_BAND_HZ = (2.0, 30.0)
NOTCH_POINTS = 800
#: Closed-loop eigenvalues above this frequency (Hz) are left out of the least damping ratio:
#: undamped structural modes far above the servo band would hide the load mode's damping.
DAMPING_MAX_HZ = 50.0
#: An eigenvalue with real part above this fraction of its modulus is unstable.
UNSTABLE_RTOL = 1e-9


@dataclass(frozen=True)
class ActuatorMetrics:
    """Loop-break margins and piston notch of one actuator."""

    gain_margin_db: float         # dB, inf without a phase crossover
    phase_crossover_hz: float     # Hz
    phase_margin_deg: float       # deg, inf without a gain crossover
    gain_crossover_hz: float      # Hz
    notch_hz: float               # Hz, NaN without a notch in the band


@dataclass(frozen=True)
class ModelMetrics:
    """The metrics of one MASV model (see module docstring)."""

    actuators: dict               # name -> ActuatorMetrics
    pendulum_hz: tuple            # n_gimbal_modes, ascending
    load_resonance_hz: tuple      # n_gimbal_modes, ascending
    least_damping_ratio: float    # over oscillatory closed-loop eigenvalues below damping_max_hz
    least_damped_hz: float        # its natural frequency, Hz
    max_real_part: float          # 1/s, largest real part of any closed-loop eigenvalue
    stable: bool

    @property
    def least_phase_margin_deg(self) -> float:
        return min(a.phase_margin_deg for a in self.actuators.values())

    @property
    def least_gain_margin_db(self) -> float:
        return min(a.gain_margin_db for a in self.actuators.values())


def model_metrics(model: MasvModel, *, notch_band_hz=NOTCH_BAND_HZ, notch_points: int = NOTCH_POINTS,
                  damping_max_hz: float = DAMPING_MAX_HZ) -> ModelMetrics:
    """Every metric of ``model`` (see module docstring)."""
    loops = LoopBreaks(model)
    notches = piston_antiresonances_hz(model, band_hz=notch_band_hz, n=notch_points)
    acts = {}
    for j, name in enumerate(model.actuator_names):
        m = loops.margins(j)
        acts[name] = ActuatorMetrics(m.gain_margin_db, m.phase_crossover_hz, m.phase_margin_deg, m.gain_crossover_hz,
                                     notches[j])
    n = model.modal.n_gimbal_modes
    ev_all = np.linalg.eigvals(model.ss.A)                 # once: stability and the damping ratios
    ev = ev_all[~rigid_body_eigenvalues(ev_all, model.modal.n_body_modes, model.modal.rigid_tol_hz)]   # free vehicle
    unstable = ev.real > UNSTABLE_RTOL * np.maximum(np.abs(ev), 1.0)
    osc = [e for e in closed_loop_eigenvalues(model, ev_all)
           if abs(e.value.imag) > 0 and e.frequency_hz <= damping_max_hz]
    least = min(osc, key=lambda e: e.damping_ratio) if osc else None
    return ModelMetrics(
        actuators=acts,
        pendulum_hz=tuple(float(x) for x in pendulum_modes(model, n).frequencies_hz),
        load_resonance_hz=tuple(float(x) for x in load_resonance_modes(model, n).frequencies_hz),
        least_damping_ratio=float(least.damping_ratio) if least else float("nan"),
        least_damped_hz=float(least.frequency_hz) if least else float("nan"),
        max_real_part=float(ev.real.max()),
        stable=not bool(np.any(unstable)))
