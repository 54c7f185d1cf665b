"""V6 and V7: the structure with the actuators as springs, and its static load stiffness.

V6: the lowest open-loop eigenfrequencies with every actuator a spring ``K_ac`` (``x_i`` frozen):
MASV's pendulum modes and the Exudyn linearisation against the full FE model (SPEC 4.3).
V7: the load stiffness ``K_s = 1/C_s`` of paper Eq. 52 (every elastic mode static, exact residual)
against Exudyn's static compliance, actuator by actuator and as the whole matrix (cross-actuator
coupling through the backup structure included).  With loads (gravity on the engines, thrust) both
sides are taken with the loads' stiffness, as Exudyn's linearisation has it: MASV's
:func:`loaded_load_compliance` (the FE modes with ``K_tilde`` of SPEC 4.2, gimbal springs removed,
follower thrust symmetrised as on the Exudyn side); without loads it is exactly Eq. 52.
"""
from __future__ import annotations

import numpy as np

from masv.analysis import load_resonance_frequencies_hz, pendulum_modes
from masv.partition import load_stiffness, partition_modes

from .. import tolerances as tol
from ..checks import CaseResult, bound_check, relative_check

#: A cutoff below every elastic mode (Hz): only the rigid gimbal modes dynamic (Eq. 52's K_s).
RIGID_ONLY_CUTOFF_HZ = 1e-9
#: V6 compares MASV's spring modes below this fraction of the cutoff: the quasi-static modes above
#: f_c (inertia neglected) limit MASV's accuracy as a mode approaches f_c (0.43 % at 49 Hz = 0.49 f_c
#: on core-stage-ambient, 3.8e-4 on the 7.9 Hz single-engine pendulum modes); below f_c / 4 the error
#: stays within tolerances.V6_REL_MASV.  Exudyn is compared on every mode up to the same count.
V6_CUTOFF_FRACTION = 0.25
#: Exudyn (no quasi-static modes) is compared on the spring modes below this fraction of f_c ...
V6_EXUDYN_FRACTION = 0.5
#: ... and at most this many elastic modes beyond the gimbal modes.
V6_MAX_EXTRA_MODES = 8
#: The full FEM's rigid actuators (load resonance, SPEC 4.3): springs of these multiples of ``K_ac``,
#: extrapolated to infinite stiffness (Richardson: the frequency goes as ``f_inf + c / factor``).  A
#: single stiffer penalty is not better: on the free single engine 1e8 ``K_ac`` puts the second load
#: resonance 6.6e-4 off and 1e10 the first 0.16 off (the shift-invert operator's conditioning);
#: 1e5 and 1e6, extrapolated, agree with MASV's rigid-actuator modes to 1.2e-7 there.
RIGID_ACTUATOR_FACTORS = (1e5, 1e6)


def rigid_actuator_frequencies_hz(system, K_ac, n: int) -> np.ndarray:
    """The lowest ``n`` eigenfrequencies (Hz) of the full FEM with rigid actuators (module docstring)."""
    from fem_models.modes import full_fem_frequencies_hz

    (a1, a2) = RIGID_ACTUATOR_FACTORS
    f1, f2 = (full_fem_frequencies_hz(system, n, actuator_stiffness=a * np.asarray(K_ac, float), loads=True)
              for a in (a1, a2))
    return (a2 * f2 - a1 * f1) / (a2 - a1)


def loaded_load_compliance(modal) -> np.ndarray:
    """Inertia-relieved stroke compliance (m x m, m/N) of the structure with the engines free on
    their gimbals and the loads' stiffness: the counterpart of
    :func:`multibody.linearize.static_load_compliance` in modal coordinates.

    ``K = Omega^2 + sym(K_tilde)`` over every computed mode (SPEC 4.2's ``K_tilde`` with ``K_n = 0``:
    Eq. 52 is the structure's compliance, gimbals free; ``sym``: the follower thrust's
    antisymmetric part dropped, as on the Exudyn side), its modes ``(w2, V)`` (unit modal mass),
    the ``2 n_e`` lowest (the gimbal modes, now the gravity/thrust pendulums) removed:
    ``C = sum_{k >= 2 n_e} (V^T Gamma)_k (V^T Gamma)_k^T / w2_k + R_res`` (``R_res``, the modes not
    computed, unloaded: SPEC 4.5).  With ``K_tilde = 0`` this is Eq. 52's ``C_s`` with every elastic
    mode static."""
    import dataclasses

    from masv.physics import modal_load_stiffness

    engines = tuple(dataclasses.replace(e, K_n=np.zeros((3, 3))) for e in modal.engines)
    Kt = modal_load_stiffness(engines, modal.gravity, slice(None))
    K = np.diag(modal.omega ** 2) + 0.5 * (Kt + Kt.T)
    w2, V = np.linalg.eigh(K)
    gam = V.T @ modal.gamma
    el = slice(modal.n_rigid, None)
    C = (gam[el].T / w2[el]) @ gam[el]
    if modal.R_res is not None:
        C = C + modal.R_res
    return 0.5 * (C + C.T)


def v6(f, res: CaseResult) -> np.ndarray:
    """Spring-mode frequencies, MASV and Exudyn against the full FEM.  Returns the full-FEM
    frequencies (Hz) of the compared modes (V10's reference)."""
    from fem_models.modes import full_fem_frequencies_hz
    from multibody.linearize import spring_eigenfrequencies_hz

    st, modal = f.settings, f.modal
    n_e = len(f.hardware.engines)
    fp = pendulum_modes(f.masv).frequencies_hz
    n6 = int(max(modal.n_gimbal_modes, np.sum(fp < V6_EXUDYN_FRACTION * st.cutoff_hz)))
    n6 = min(n6, 2 * n_e + V6_MAX_EXTRA_MODES)
    n_masv = min(n6, int(max(modal.n_gimbal_modes, np.sum(fp < V6_CUTOFF_FRACTION * st.cutoff_hz))))
    # a free vehicle: its rigid-body modes stay at 0 Hz in all three (actuator forces are internal);
    # MASV's pendulum set leaves them out, the full FEM and Exudyn lists skip them here
    nb = modal.n_body_modes
    f_fem = full_fem_frequencies_hz(f.system, n6 + nb, actuator_stiffness=f.actuator_stiffness, loads=True)
    f_ex = spring_eigenfrequencies_hz(f.exudyn, n6 + nb, parts=f.linear.parts)
    if nb:
        rigid = np.concatenate([f_fem[:nb], f_ex[:nb]])
        f_first = min(f_fem[nb], f_ex[nb])
        res.checks.append(bound_check("V6", f"the {nb} rigid-body modes of the free vehicle: largest frequency / "
                                      "first flexible one", "1", float(np.abs(rigid).max() / f_first), "relative",
                                      tol.RIGID_BODY_REL, "0 (free-free)", "full FEM and Exudyn (actuators frozen)"))
        f_fem, f_ex = f_fem[nb:], f_ex[nb:]
    for k in range(n6):
        if k < n_masv:
            res.checks.append(relative_check("V6", f"spring mode {k + 1} frequency", "Hz", f_fem[k], "full FEM",
                                             fp[k], f"MASV (f_c {st.cutoff_hz:g} Hz)", tol.V6_REL_MASV,
                                             note=f"MASV compared below {V6_CUTOFF_FRACTION:g} f_c: its quasi-static "
                                                  "modes above f_c limit its accuracy as a mode approaches f_c"))
        res.checks.append(relative_check("V6", f"spring mode {k + 1} frequency", "Hz", f_fem[k], "full FEM",
                                         f_ex[k], "Exudyn (actuators frozen)", tol.V6_REL_EXUDYN))
    return f_fem


def v6_load_resonance(f, res: CaseResult) -> np.ndarray:
    """Load-resonance frequencies (actuators rigid, SPEC 4.3): MASV against the full FEM with rigid
    actuators (:func:`rigid_actuator_frequencies_hz`).  Returns the full-FEM ones (Hz)."""
    modal, st = f.modal, f.settings
    n, nb = modal.n_gimbal_modes, modal.n_body_modes
    f_fem = rigid_actuator_frequencies_hz(f.system, f.actuator_stiffness, n + nb)[nb:]
    fl = load_resonance_frequencies_hz(f.masv)
    for k in range(n):
        res.checks.append(relative_check("V6", f"load-resonance mode {k + 1} frequency (actuators rigid)", "Hz", f_fem[k],
                                         "full FEM", fl[k], f"MASV (f_c {st.cutoff_hz:g} Hz)", tol.V6_REL_MASV,
                                         note="set by the structure alone: the backup structure's compliance at the "
                                              "actuators and the gimbal, with the loads' stiffness"))
    return f_fem


def v7(f, res: CaseResult) -> None:
    from multibody.linearize import static_load_compliance

    names = f.hardware.actuator_names
    m = len(names)
    sc = static_load_compliance(f.exudyn, f.linear.parts)
    loads = any(e.thrust != 0 for e in f.modal.engines) or (bool(np.any(np.asarray(f.modal.gravity) != 0))
                                                             and any(e.mass > 0 for e in f.modal.engines))
    if loads:
        Cm = loaded_load_compliance(f.modal)
        Ks = 1.0 / np.diag(Cm)
        label = "MASV Eq. 52 with the loads' stiffness (exact residual)"
    else:
        Ks = load_stiffness(f.modal, RIGID_ONLY_CUTOFF_HZ)      # rigid modes dynamic, every elastic mode static
        Cm = partition_modes(f.modal, RIGID_ONLY_CUTOFF_HZ, residual=True).C_s
        label = "MASV Eq. 52 (exact residual)"
    for j, a in enumerate(names):
        res.checks.append(relative_check("V7", f"load stiffness K_s[{a}]", "N/m", Ks[j], label,
                                         sc["K_L"][j], "Exudyn static compliance", tol.V7_REL,
                                         note="inertia-relieved elastic compliance, gimbals free"
                                              + (", with gravity and thrust stiffness on both sides" if loads else ""),
                                         signals=(a,)))
    scale = np.sqrt(np.outer(np.diag(Cm), np.diag(Cm)))
    err = np.abs(sc["C"] - Cm) / scale
    jk = np.unravel_index(np.argmax(err), err.shape)
    coup = np.abs(Cm / scale - np.eye(m))
    res.checks.append(bound_check(
        "V7", "static compliance matrix C_s, every entry (cross-actuator coupling included)", "1",
        float(err.max()), "relative", tol.V7_REL, label, "Exudyn static compliance",
        note=f"|C_ex - C_masv|_jk / sqrt(C_jj C_kk), largest at ({names[jk[0]]}, {names[jk[1]]}); "
             f"largest coupling |C_jk|/sqrt(C_jj C_kk) = {coup.max():.3g}"))
