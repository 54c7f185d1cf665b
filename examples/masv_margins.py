"""A MASV model from modal data: its pendulum and load-resonance modes, DC gain and loop margins.

MASV (paper Sections 3-4) couples hydraulic actuators to the modes of a structure.  Its input is
modal data (:class:`masv.modal_data.ModalData`): mode frequencies, each actuator's stroke
participation ``gamma`` and the exact residual flexibility ``R_res`` of the modes not kept.  The
smallest such model is the simplex load written as modal data
(:func:`masv.simplex.simplex_modal_data`): one rigid gimbal mode with ``eta = sqrt(J_n) beta``,
``gamma = R / sqrt(J_n)`` and the load spring as the residual ``R_res = 1/K_L``.  Here the gimbal
also carries a spring ``K_n = 1e6 N m/rad`` (feedlines), so

    pendulum mode     f_p = sqrt((K_T R^2 + K_n) / J_n) / (2 pi)    Hz   (paper Eq. 9)
    load resonance    f_L = sqrt((K_L R^2 + K_n) / J_n) / (2 pi)    Hz   (paper Eq. 10)

with ``K_T = (1/K_L + 1/K_ac)^-1`` (N/m).  The servo is an integrating position loop: at steady
state the valve torque ``u = k_tm i_c - k_fb x_a - k_d z_d'`` (paper Eq. 14) is zero and ``z_d' = 0``,
so the closed-loop stroke per command at zero frequency is ``x_a / i_c = k_tm / k_fb`` (m/A),
whatever the load.

The loop-break margins (paper Figure 5) are those of the valve loop broken at the actuator's
summing junction with every other loop closed; a margin is the distance of the loop's crossings
from -1 (:mod:`masv.margins`), judged against the classic 6 dB / 30 deg requirement.

Run: ``python examples/masv_margins.py``
"""
from __future__ import annotations

from masv.analysis import closed_loop_response, load_resonance_frequencies_hz, loop_break_margins, pendulum_frequencies_hz
from masv.model import build_masv
from masv.params import rs25_reference
from masv.simplex import simplex_modal_data

#: Gimbal stiffness of this example, N m/rad.
K_N = 1.0e6


def main() -> dict:
    actuator, load = rs25_reference()
    load = load.replace(K_n=K_N)
    modal = simplex_modal_data(load)                 # one rigid mode + the load spring as residual
    model = build_masv(modal, [actuator])
    dc = closed_loop_response(model, [1e-5], outputs=["x_a[A1]"], inputs=["i_c[A1]"])[0, 0, 0]
    margins = loop_break_margins(model, "A1")
    result = {
        "pendulum_hz": float(pendulum_frequencies_hz(model)[0]),
        "load_resonance_hz": float(load_resonance_frequencies_hz(model)[0]),
        "dc_gain_m_per_A": float(dc.real),
        "gain_margin_db": margins.gain_margin_db,
        "phase_margin_deg": margins.phase_margin_deg,
    }
    print(f"MASV from modal data: {modal.n_modes} mode(s), {modal.n_actuators} actuator, K_n = {K_N:g} N m/rad")
    print(f"pendulum mode:          {result['pendulum_hz']:.4f} Hz")
    print(f"load resonance:         {result['load_resonance_hz']:.4f} Hz")
    print(f"x_a/i_c at 1e-5 Hz:     {result['dc_gain_m_per_A']:.6f} m/A (k_tm / k_fb = {actuator.k_tm / actuator.k_fb:g})")
    print(f"gain margin:            {margins.gain_margin_db:.2f} dB at {margins.phase_crossover_hz:.2f} Hz (required 6 dB)")
    print(f"phase margin:           {margins.phase_margin_deg:.2f} deg at {margins.gain_crossover_hz:.2f} Hz (required 30 deg)")
    return result


if __name__ == "__main__":
    main()
