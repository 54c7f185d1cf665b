"""MASV at a given amplitude: the describing-function equivalents inserted into the linear model (V12).

At a vectoring test's response amplitudes (gimbal rotation amplitude ``theta`` rad, load-path
deflection amplitude ``d`` m, frequency ``w``), each nonlinear option of
:class:`fem_models.hardware.nonlinear.Nonlinear` becomes a linear element (:mod:`masv.describing`):

* friction -> an equivalent gimbal damping ``D_n = (4 T_c / (pi theta w) + c_v) (a1 a1^T + a2 a2^T)``
  added to each engine's ``D_n`` (the regularised law's first harmonic, :func:`masv.describing.numerical`,
  when ``theta w`` is not large against the velocity scale);
* deadband and load spring -> an equivalent actuator stiffness ``K_ac N(d)`` (the first harmonic
  of the composite law, closed forms in :mod:`masv.describing`);
* bearing (a linear element, no amplitude) with the gimbal block -> a block node
  (:func:`with_block`, below).  :func:`with_bearing` is the quasi-static, friction-free form of the
  same bearing: a residual stroke flexibility ``R_res += A^T A / K_b`` (``A`` the (2 x m) gimbal-axis
  torque arms of one engine's actuators), in series with the structure's load stiffness: in the
  notch ``1/K = 1/(K_L r^2) + 1/K_b``.  The correlation fit (:mod:`verification.correlate`) uses
  :func:`with_block` where :func:`block_node_holds`, this form elsewhere.

**The gimbal block node** (the topology of :func:`multibody.nonlinear.gimbal_host`).  With
the bearing on, the Cardan joint carries the gimbal block, the actuators' engine points are on the
block, friction acts between the structure and the block, and the engine hangs on the block through
``K_b`` (and ``D_b + beta K_b``, SPEC 4.4) about pitch and yaw; the gimbal spring ``K_n``/``D_n``
stays between structure and engine (:mod:`multibody.gimbal`).  Generalised coordinates: MASV's
modal ``eta`` (in which the block turns with the engine) and, per engine, the bearing deflection
``delta = theta_b - theta_e`` (gimbal-axis components, rad).  With ``theta_e = psi_tilde eta`` the
engine's rotation relative to the structure and ``theta_b = theta_e + delta`` the block's::

    T = 1/2 eta'^T eta' + 1/2 J_b |delta'|^2
    V = 1/2 eta^T Omega^2 eta + 1/2 K_b |delta|^2
    R = 1/2 theta_e'^T D_n theta_e' + 1/2 c |theta_b'|^2 + 1/2 (D_b + beta K_b) |delta'|^2   (dissipation)
    x_a,j = Gamma_j^T eta + arm_j . delta                                               (stroke)

(``c``: friction's equivalent damper at the dwell's amplitude).  The mass-normalised coordinate
``q = sqrt(J_b) delta`` is an extra mode: ``omega_b^2 = K_b / J_b``, ``Gamma_q = arm / sqrt(J_b)``
(the block's engine points move with ``delta``), no engine rotation and no gimbal translation in it
(so gravity, follower thrust and ``K_n``, ``D_n`` do not see it), zeta ``beta omega_b / 2``.  Two
rotational elements enter MASV as engine entries without mass or thrust (:class:`masv.modal_data.EngineModal`
carries a relative-rotation slope and a damper ``D_n`` on it): ``<engine>-block``, whose slope is
the engine's on ``eta`` and ``axes / sqrt(J_b)`` on ``q`` (``theta_b``), with ``D_n = c axes axes^T``;
and, when ``D_b > 0``, ``<engine>-bearing``, slope ``axes / sqrt(J_b)`` on ``q`` only (``delta``),
``D_n = D_b axes axes^T``.  Lagrange's equations of ``T, V, R`` are then exactly MASV's.

Eliminating the block (massless, ``J_b -> 0``; Laplace ``s``; ``Z_b = K_b (1 + s beta) + s D_b``,
``Z_f = s c``), its torque balance ``A F = Z_b delta + Z_f theta_b`` gives::

    delta = (A F - Z_f theta_e) / (Z_b + Z_f)
    torque on the engine  Z_b delta = Z_b/(Z_b+Z_f) A F - [Z_b Z_f/(Z_b+Z_f)] theta_e

the actuator torque reaches the engine through ``Z_b/(Z_b+Z_f)`` and the engine sees the Maxwell
element ``Z_b Z_f / (Z_b + Z_f)`` (:func:`masv.describing.maxwell`) to the structure, which carries
the rest of the friction torque.  Limits: ``K_b -> inf``: ``delta -> 0``, the block is the engine
(friction a gimbal damper on the engine, the model without a bearing); ``c -> 0``: the block's
static compliance ``Gamma_q Gamma_q^T / omega_b^2 = A^T A / K_b`` is :func:`with_bearing`'s.

Where it holds in MASV: the block's own frequency (``sqrt(K_b/J_b)``, 1125 Hz for the shipped set)
is normally above the cutoff, so ``q`` is a static mode; MASV applies a gimbal damper to static
modes only with the Kelvin-Voigt loaded condensation (:mod:`masv.model`; a structurally damped case,
the default), which :func:`equivalent_model` then uses.  Without it (an undamped case with ``q``
static) the block's friction and ``D_b`` would be lost on ``q``; :func:`block_node_holds` is False
there and the model keeps the old placement (friction on the engine, the bearing in ``R_res``),
which V12 flags (``tolerances.V12_BEARING_FRICTION_RATIO``).  Neglected: the block's cross
inertia ``J_b theta_e'' . delta`` and its 20-50 kg translating with the gimbal point
(``J_b omega^2 / K_b ~ 1e-4`` at the notch).

Then the MASV notch of ``|x_a / i_c|`` (:func:`masv.analysis.piston_antiresonance_hz`) is the
describing-function prediction of the apparent load resonance at that amplitude.
"""
from __future__ import annotations

import dataclasses
import math

import numpy as np

from fem_models.hardware import gimbal_torque_arm
from masv import describing
from masv.analysis import piston_antiresonance_hz

from .formulations import build_masv_model, static_damping_of


def equivalent_stiffness(hardware, actuator, d: float, bias: float = 0.0) -> float:
    """Equivalent load-path stiffness of ``actuator`` at deflection amplitude ``d`` about a static
    deflection ``bias`` (the gravity/thrust preload: a preloaded deadband is not crossed while
    ``|bias| > b + d``), N/m.  Closed forms without bias, the first harmonic of the law by
    quadrature with one (the dual-input describing function)."""
    nl = hardware.nonlinear
    K = actuator.params.K_ac
    if nl.deadband is None and nl.load_spring is None:
        return K
    from multibody.nonlinear import load_path_force   # the law the Exudyn model uses
    if d <= 0:
        return 0.0 if (nl.deadband is not None and abs(bias) <= nl.deadband.half_width) else K
    if bias == 0.0 and nl.load_spring is None:
        return describing.deadband_gain(d, nl.deadband.half_width, K)
    if bias == 0.0 and nl.deadband is None:
        return describing.cubic_gain(d, K, nl.load_spring.cubic)
    return describing.numerical(lambda x, v: load_path_force(K, bias + x, nl), d).real


def with_bearing(modal, hardware, K_b: float):
    """``modal`` with the bearing's stroke flexibility ``A^T A / K_b`` added to ``R_res`` (module docstring)."""
    m = len(modal.actuator_names)
    R = np.zeros((m, m)) if modal.R_res is None else np.array(modal.R_res, float)
    for e in hardware.engines:
        idx = [j for j, n in enumerate(modal.actuator_names) if modal.actuator_engine[j] == e.name]
        acts = {a.name: a for a in hardware.actuators}
        A = np.column_stack([gimbal_torque_arm(e, acts[modal.actuator_names[j]]) for j in idx])   # (2, k)
        R[np.ix_(idx, idx)] += A.T @ A / K_b
    return dataclasses.replace(modal, R_res=R)


def block_node_holds(modal, hardware, settings) -> bool:
    """True when MASV realises the gimbal block node exactly (module docstring): the block's mode is
    dynamic at the case's cutoff, or the static modes are Kelvin-Voigt (then with the loaded
    condensation)."""
    b = hardware.nonlinear.bearing
    if b is None:
        return False
    f_b = math.sqrt(b.stiffness / b.block_inertia) / (2 * math.pi)
    return settings.cutoff_hz is None or f_b < settings.cutoff_hz or static_damping_of(modal, settings) is not None


def with_block(modal, hardware, c: float = 0.0, beta: float | None = None):
    """``modal`` with each engine's gimbal block (module docstring): the bearing modes ``q`` (two per
    engine, ``omega_b = sqrt(K_b / J_b)``, zeta ``beta omega_b / 2``), the ``<engine>-block`` entries
    with friction's equivalent damper ``c`` (N m s/rad) and, with ``D_b > 0``, the ``<engine>-bearing``
    entries.  ``beta`` (s): the structural damping's stiffness factor (SPEC 4.4), or None."""
    from masv.modal_data import EngineModal

    b = hardware.nonlinear.bearing
    J = b.block_inertia
    w_b = math.sqrt(b.stiffness / J)
    n_e, K = modal.n_engines, modal.n_modes
    p = int(np.searchsorted(modal.omega, w_b, side="right"))       # keep the modes sorted
    at = [p] * (2 * n_e)
    acts = {a.name: a for a in hardware.actuators}
    G_q = np.zeros((2 * n_e, len(modal.actuator_names)))
    for j, name in enumerate(modal.actuator_names):
        i = modal.engine_names.index(modal.actuator_engine[j])
        G_q[2 * i:2 * i + 2, j] = gimbal_torque_arm(hardware.engine(modal.actuator_engine[j]), acts[name]) / math.sqrt(J)
    zeta_b = 0.0 if not beta else beta * w_b / 2

    def widen(x, q_cols):                        # (3, K) slope -> (3, K + 2 n_e), q columns given
        return np.insert(np.asarray(x, float), at, q_cols, axis=1)

    zero = np.zeros((3, 2 * n_e))
    engines, blocks, bearings = [], [], []
    for i, e in enumerate(modal.engines):
        a = np.asarray(e.axes, float)
        on_q = zero.copy()
        on_q[:, 2 * i:2 * i + 2] = a / math.sqrt(J)
        engines.append(dataclasses.replace(e, psi_beta=widen(e.psi_beta, zero), psi_0=widen(e.psi_0, zero),
                                           phi_0=widen(e.phi_0, zero)))
        element = dict(mass=0.0, r_cg=np.zeros(3), thrust=0.0, u0=e.u0, axes=a, K_n=np.zeros((3, 3)))
        blocks.append(EngineModal(f"{e.name}-block", widen(e.psi_beta, on_q), widen(e.psi_0, zero), widen(e.phi_0, zero),
                                  D_n=c * (a @ a.T), **element))
        if b.damping > 0:
            bearings.append(EngineModal(f"{e.name}-bearing", widen(np.zeros((3, K)), on_q), np.zeros((3, K + 2 * n_e)),
                                        np.zeros((3, K + 2 * n_e)), D_n=b.damping * (a @ a.T), **element))
    extra = blocks + bearings
    S_res = modal.S_res
    if S_res is not None:          # the block turns with the engine in the modes not computed
        S_res = np.concatenate([S_res, S_res, np.zeros((len(bearings),) + S_res.shape[1:])], axis=0)
    return dataclasses.replace(modal, omega=np.insert(modal.omega, at, w_b), zeta=np.insert(modal.zeta, at, zeta_b),
                               gamma=np.insert(modal.gamma, at, G_q, axis=0), engines=tuple(engines + extra),
                               S_res=S_res)


def equivalent_damping(hardware, theta: float, omega: float) -> float:
    """Equivalent gimbal damping of the friction at rotation amplitude ``theta``, rate ``omega``, N m s/rad."""
    fr = hardware.nonlinear.friction
    if fr is None:
        return 0.0
    if theta * omega > 20 * fr.velocity_scale:
        return describing.coulomb_damping(fr.coulomb_torque, theta, omega) + fr.viscous
    law = lambda x, v: fr.coulomb_torque * math.tanh(v / fr.velocity_scale) + fr.viscous * v  # noqa: E731
    return describing.numerical(law, theta, omega).imag / omega


def equivalent_model(modal, hardware, settings, theta: float, d: float, omega: float, bias: dict | None = None):
    """The MASV model with every nonlinear option replaced by its equivalent at these amplitudes
    (``bias``: static load-path deflection per actuator name, m; default 0).  With the bearing on,
    the gimbal block node (:func:`with_block`) where it holds (:func:`block_node_holds`), else the
    old placement (the bearing in ``R_res``, friction's damper on the engine)."""
    c = equivalent_damping(hardware, theta, omega)
    condensation = None
    if hardware.nonlinear.bearing is not None and block_node_holds(modal, hardware, settings):
        beta = static_damping_of(modal, settings)
        modal = with_block(modal, hardware, c, beta)
        if beta is not None:
            condensation = "loaded"                  # the block's damper on its static mode (module docstring)
        c = 0.0
    elif hardware.nonlinear.bearing is not None:
        modal = with_bearing(modal, hardware, hardware.nonlinear.bearing.stiffness)
    if c > 0:
        engines = []
        for e in modal.engines:
            a = np.asarray(e.axes)
            engines.append(dataclasses.replace(e, D_n=e.D_n + c * (a @ a.T)))
        modal = dataclasses.replace(modal, engines=tuple(engines))
    acts = tuple(dataclasses.replace(a, params=dataclasses.replace(a.params, K_ac=equivalent_stiffness(hardware, a, d, (bias or {}).get(a.name, 0.0))))
                 for a in hardware.actuators)
    return build_masv_model(modal, dataclasses.replace(hardware, actuators=acts), settings, condensation=condensation)


def predicted_notch_hz(modal, hardware, settings, actuator: str, theta: float, d: float, omega: float,
                       band_hz=(1.0, 40.0), bias: dict | None = None) -> float:
    """Describing-function prediction of the apparent load-resonance notch of ``actuator``, Hz."""
    return piston_antiresonance_hz(equivalent_model(modal, hardware, settings, theta, d, omega, bias), actuator,
                                   band_hz=band_hz)


def predicted_dwell_response(modal, hardware, settings, actuator: str, freqs_hz, theta, d,
                             bias: dict | None = None) -> np.ndarray:
    """Describing-function prediction of a stepped-sine test: at each dwell frequency ``f_k`` the
    MASV ``x_a / i_c`` of ``actuator`` with the equivalent elements at that dwell's own response
    amplitudes ``theta_k`` (rad) and ``d_k`` (m), complex.  A first-harmonic balance point by point:
    what the describing functions claim a steady-state dwell measures."""
    from masv import signals
    from masv.frequency import frequency_response

    out = np.empty(len(freqs_hz), complex)
    for k, (fk, th, dk) in enumerate(zip(freqs_hz, theta, d)):
        m = equivalent_model(modal, hardware, settings, float(th), float(dk), 2 * math.pi * float(fk), bias)
        out[k] = frequency_response(m, np.atleast_1d(float(fk)), [signals.command(actuator)],
                                    [signals.actuator_signal("x_a", actuator)])[0, 0, 0]
    return out
