"""The MASV modal state-space model for many actuators and engines (paper Sections 3-4, SPEC 4.2).

The model is assembled as an interconnection of two parts, which is also how the fast frequency
response works (``masv.frequency``):

* the **modal part**: the J dynamic modes, ``eta'' + D eta' + Omega^2 eta = E_in v``, whose outputs
  are the modal slopes ``w_pos = E_pos eta`` and ``w_vel = E_vel eta'``.  ``E_in`` stacks
  ``[Gamma, psi_tilde_e^T, psi_beta_e^T, phi_0_e^T]`` and ``E_pos`` stacks ``[Gamma^T; psi_tilde_e; psi_beta_e]``;
* the **port part**: the 4 hydraulic states per actuator and every static term (``K_0``, ``C_s``,
  ``S``, gimbal springs and dampers, gravity and follower thrust), mapping ``[w, i_c, tau_ext]`` to the
  generalised loads ``v = [f, g_rel,e, g_abs,e, f_0,e]`` and the outputs.

Port equations (SPEC 4.2; paper Eqs. 38, 41-43, 55-61 with SPEC's sign fixes)::

    f      = K_0 (x_i - Gamma^T eta)                      (Eq. 57)
    x_a    = Gamma^T eta + C_s f                          (Eq. 55)
    x_i'   = Q / A_p                                       (Eq. 3)
    z_d'   = -z_d / tau_d + f / A_p                        (Eq. 41)
    Q'     = z_v
    z_v'   = -2 zeta_v omega_v z_v - omega_v^2 Q + k_v omega_v^2 u,  u = k_tm i_c - k_fb x_a - k_d z_d'   (Eqs. 14, 42)
    g_rel  = -K_n psi_tilde eta - D_n psi_tilde eta'     (gimbal spring/damper, Eqs. 27-28)
    g_abs  = m [g]x [r]x psi_beta eta + tau_ext           (gravity torque on the engine, Eq. 27)
    f_0    = -F_T [u0]x psi_beta eta                      (follower thrust at the gimbal, Eq. 30)
    beta_e = psi_tilde_e eta + S_e f                      (Eq. 61)

so that ``eta'' = Gamma f - D_eff eta' - (Omega^2 + K_tilde) eta + sum_e psi_beta_e^T tau_ext,e`` (Eq. 59).

With the loaded static condensation (SPEC 4.5, :mod:`masv.partition`) the modal slopes are those of
the whole displacement ``eta_d + eta_s``: ``E_pos`` holds ``Gamma_out^T`` and ``psi - psi_s P`` in place
of ``Gamma^T`` and ``psi``, and the port adds the static slopes ``psi_s A^-1 Gamma_s f`` to the engine
slopes before the load terms (``S_load``), so that the loads projected on the dynamic modes give
``Gamma_in f`` and the condensed stiffness ``Omega_d^2 + K_tilde_dd - K_tilde_ds A^-1 K_tilde_sd``.

**The condensation forms** (SPEC 4.5), named by ``condensation`` and ``structural_beta``:

* ``paper``, quasi-static: Eqs. 52-61, the static modes follow ``Omega_s^-2 (Gamma_s f + psi_beta,s^T tau_ext)``
  and carry no load stiffness;
* ``loaded``, quasi-static: SPEC 4.5, ``eta_s = A^-1 (Gamma_s f + psi_beta,s^T tau_ext - K_tilde_sd eta_d)``;
* ``paper`` or ``loaded`` with Kelvin-Voigt static modes (``structural_beta``, below): the static
  modes are first-order states; with ``loaded`` every load term acts on them, the gimbal damper
  included, from ``eta_d'`` and from their own rate.

In every form ``tau_ext`` loads the static modes.  The quasi-static forms give the static modes no
rate of their own: the gimbal damper acts on the dynamic part only (``E_vel`` holds ``psi_tilde_d``,
so ``D_eff = diag(2 zeta omega)_d + sum_e psi_tilde_d^T D_n psi_tilde_d``, symmetric); a form that
gives them a rate carries all of it (the Kelvin-Voigt forms).

**Damped static modes (Kelvin-Voigt, beyond the paper).**  With stiffness-proportional structural
damping ``C = beta K_struct`` (SPEC 4.4) every static mode has the loss factor ``beta omega``, which the
quasi-static forms above drop (at 10 Hz and beta = 1.6e-4 s that is 0.01 rad of phase on each static
mode's share of the stroke, 11 deg on a stroke transfer near its notch).  Dropping only the inertia of
the static modes, not their damping, gives Eq. 52/SPEC 4.5 with the Kelvin-Voigt compliance
``(Omega_s^2 (1 + s beta) + K_tilde_ss)^-1`` per static set and ``R_res / (1 + s beta)`` for the modes
not computed.  ``build_masv(..., structural_beta=beta)`` realises it exactly with first-order port
states (after the 4 m hydraulic states): the static modes ``eta_s`` (n_s states)::

    (beta Omega_s^2 + D_n,ss) eta_s' = Gamma_s f - Omega_s^2 eta_s + [psi_tilde_s^T g_rel + psi_beta_s^T g_abs + phi_0,s^T f_0]

(the bracket, the loads of SPEC 4.2 evaluated on the whole displacement ``eta_d + eta_s``, only with the
loaded condensation; ``D_n,ss = sum_e psi_tilde_s^T D_n psi_tilde_s``) and the residual's filtered
force ``f_r`` (m states) ``beta f_r' = f - f_r``, with ``x_a = Gamma_d^T eta_d + Gamma_s^T eta_s + R_res f_r``,
``f = K_ac (x_i - x_a)`` and ``beta_e = psi_tilde_e (eta_d + eta_s) + S_res,e f_r``.  At ``s = 0`` this is
exactly the quasi-static model (``C_s``, ``K_0`` and every derived quantity of SPEC 4.3 are its DC
values); the new eigenvalues are real, near ``-1/beta`` (about -6e3 1/s), far above every band the
suite compares.  Time simulation: the states are stiff (time constant beta ~ 1e-4 s); the suite
simulates MASV with ``control.forced_response``, whose matrix-exponential discretisation is exact
for the piecewise-linear input at any step, so no stiff integrator is needed.  ``structural_beta``
None (or 0) keeps the paper's quasi-static form.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import control
import numpy as np

from . import signals
from .modal_data import ModalData
from .params import ActuatorParams
from .partition import Partition, effective_stiffness, partition_modes
from .physics import follower_thrust_stiffness, gravity_stiffness, modal_load_stiffness, skew  # noqa: F401 (skew re-exported)
from .validation import ValidationError


@dataclass(frozen=True)
class PortSystem:
    """The port part as a state-space map (see module docstring).

    Inputs, in order: ``w_gamma`` (m), per engine ``w_rel`` (3) and ``w_abs`` (3), per engine
    ``w_vel`` (3), then ``i_c`` (m), ``tau_ext`` (3 per engine), and, with loop signals, the injected
    valve torques ``u_inj`` (m).  Outputs: ``v`` (m + 9 n_e), the external outputs, and with loop
    signals the valve feedback torques ``k_fb x_a + k_d z_d'`` (m).
    """

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    n_w: int          # modal-slope inputs (position + velocity)
    n_w_pos: int
    n_v: int          # generalised-load outputs
    n_ext_in: int
    n_ext_out: int


@dataclass(frozen=True)
class MasvModel:
    """An assembled MASV model.

    Attributes
    ----------
    modal : ModalData
        The modal data it was built from.
    actuators : tuple of ActuatorParams
        Per actuator, in ``modal.actuator_names`` order.
    partition : Partition
        Dynamic mode indices, static compliance ``C_s`` (m/N) and gimbal static gain ``S`` (rad/N).
    K_0 : ndarray (m, m)
        Effective actuator stiffness, N/m (Eq. 58).
    ss : control.StateSpace
        The dense model with named states, inputs and outputs (SPEC 4.2 order).
    """

    modal: ModalData
    actuators: tuple
    partition: Partition
    K_0: np.ndarray
    omega: np.ndarray        # (J,) dynamic-mode frequencies, rad/s
    damping: np.ndarray      # (J,) 2 zeta omega
    E_in: np.ndarray         # (J, n_v)
    E_pos: np.ndarray        # (n_w_pos, J)
    E_vel: np.ndarray        # (n_w_vel, J)
    port: PortSystem
    ss: control.StateSpace = field(repr=False)
    #: ``beta`` (s) of the Kelvin-Voigt static states (module docstring); None: quasi-static static modes
    structural_beta: float | None = None
    #: the load terms act on the Kelvin-Voigt static modes (loaded condensation, SPEC 4.5)
    static_loaded: bool = False

    @property
    def kelvin_voigt(self) -> bool:
        """True when the static modes and the residual are first-order (damped) port states."""
        return self.structural_beta is not None

    # -- convenient views ----------------------------------------------------------------------
    @property
    def C_s(self) -> np.ndarray:
        return self.partition.C_s

    @property
    def S(self) -> np.ndarray:
        return self.partition.S

    @property
    def cutoff_hz(self):
        return self.partition.cutoff_hz

    @property
    def n_dynamic(self) -> int:
        return self.omega.shape[0]

    @property
    def actuator_names(self) -> tuple:
        return self.modal.actuator_names

    @property
    def engine_names(self) -> tuple:
        return self.modal.engine_names

    @property
    def gamma(self) -> np.ndarray:
        """Gamma of the dynamic set, (J, m)."""
        return self.modal.gamma[self.partition.dynamic]

    @property
    def condensation(self) -> str:
        """``"paper"`` (Eqs. 52-61) or ``"loaded"`` (SPEC 4.5)."""
        return self.partition.condensation

    @property
    def gamma_in(self) -> np.ndarray:
        """Input map of the actuator forces on the dynamic modes, (J, m): ``Gamma_d`` (paper) or
        ``Gamma_d - K_tilde_ds A^-1 Gamma_s`` (loaded, SPEC 4.5)."""
        return self.partition.Gamma_in

    @property
    def gamma_out(self) -> np.ndarray:
        """Stroke map, (J, m): ``x_a = Gamma_out^T eta + C_s f``; ``Gamma_d`` (paper) or
        ``Gamma_d - (A^-1 K_tilde_sd)^T Gamma_s`` (loaded, SPEC 4.5)."""
        return self.partition.Gamma_out

    def stiffness_condensed(self) -> np.ndarray:
        """Stiffness of the dynamic modes with the actuators removed (J x J):
        ``Omega_d^2 + K_tilde_dd`` (paper), ``- K_tilde_ds A^-1 K_tilde_sd`` added (loaded, SPEC 4.5)."""
        K = np.diag(self.omega**2) + self.stiffness_tilde()
        part = self.partition
        if part.condensation == "loaded" and part.static.size:
            K_ds = modal_load_stiffness(self.modal.engines, self.modal.gravity, slice(None))[np.ix_(part.dynamic, part.static)]
            K = K - K_ds @ part.P
        return K

    @property
    def K_ac(self) -> np.ndarray:
        return np.array([a.K_ac for a in self.actuators])

    def stiffness_tilde(self) -> np.ndarray:
        """``K_tilde`` of SPEC 4.2 over the dynamic set (J x J): gimbal springs, gravity, follower thrust."""
        return modal_load_stiffness(self.modal.engines, self.modal.gravity, self.partition.dynamic)

    def damping_effective(self) -> np.ndarray:
        """``D_eff = diag(2 zeta omega) + sum_e psi_tilde^T D_n psi_tilde`` (J x J)."""
        dyn = self.partition.dynamic
        D = np.diag(self.damping)
        for e in self.modal.engines:
            pt = e.psi_tilde[:, dyn]
            D = D + pt.T @ e.D_n @ pt
        return D


def _as_actuator_list(modal: ModalData, actuators) -> tuple:
    m = modal.n_actuators
    if isinstance(actuators, ActuatorParams):
        return (actuators,) * m
    if isinstance(actuators, dict):
        missing = [n for n in modal.actuator_names if n not in actuators]
        extra = [n for n in actuators if n not in modal.actuator_names]
        if missing or extra:
            raise ValidationError("actuators", f"names must match the modal data: missing {missing}, unknown {extra}")
        actuators = [actuators[n] for n in modal.actuator_names]
    actuators = tuple(actuators)
    if len(actuators) != m:
        raise ValidationError("actuators", f"expected {m} ActuatorParams (one per actuator), got {len(actuators)}")
    for a in actuators:
        if not isinstance(a, ActuatorParams):
            raise ValidationError("actuators", f"expected ActuatorParams, got {type(a).__name__}")
    return actuators


def port_system(modal: ModalData, actuators: tuple, part: Partition, K_0: np.ndarray, *,
                loop_signals: bool = False, broken=(), structural_beta: float | None = None,
                static_loaded: bool = False) -> PortSystem:
    """Assemble the port part (see module docstring) by composing each signal as a row map.

    ``broken``: actuator indices whose valve feedback is removed from the summing junction (loop
    break of SPEC 4.3); with ``loop_signals`` the injected torques and feedback torques appear as
    extra inputs and outputs.  ``structural_beta`` (s): the static modes and the residual become
    Kelvin-Voigt port states (module docstring), loaded by ``K_tilde`` and ``D_n`` with
    ``static_loaded``; ``K_0`` is then ignored (the force is ``K_ac (x_i - x_a)`` with ``x_a`` from states).
    """
    kv = structural_beta is not None
    m, n_e = modal.n_actuators, modal.n_engines
    A_p = np.array([a.A_p for a in actuators])
    k_v = np.array([a.k_v for a in actuators])
    w_v = np.array([a.omega_v for a in actuators])
    z_v = np.array([a.zeta_v for a in actuators])
    k_fb = np.array([a.k_fb for a in actuators])
    k_d = np.array([a.k_d for a in actuators])
    tau = np.array([a.tau_d for a in actuators])
    k_tm = np.array([a.k_tm for a in actuators])

    # column layout of z = [x_p ; inputs]
    sta = part.static if kv else np.zeros(0, int)
    n_s = sta.size
    R_res = modal.R_res if kv and part.residual and modal.R_res is not None else None
    S_res = modal.S_res if R_res is not None and modal.S_res is not None else None
    n_r = m if R_res is not None else 0
    n_x = 4 * m + n_s + n_r
    sizes = [("x_i", m), ("z_d", m), ("Q", m), ("z_v", m), ("eta_s", n_s), ("f_r", n_r),
             ("w_gamma", m), ("w_engine", 6 * n_e),
             ("w_vel", 3 * n_e), ("i_c", m), ("tau", 3 * n_e)]
    if loop_signals:
        sizes.append(("u_inj", m))
    cols, start = {}, 0
    for name, n in sizes:
        cols[name] = slice(start, start + n)
        start += n
    N = start

    def sel(name, idx=None):
        s = cols[name]
        rows = np.zeros((s.stop - s.start, N))
        rows[:, s] = np.eye(s.stop - s.start)
        return rows if idx is None else rows[idx]

    X_i, Z_d, Q, Z_v = sel("x_i"), sel("z_d"), sel("Q"), sel("z_v")
    W_g = sel("w_gamma")
    W_eng = sel("w_engine")
    W_vel = sel("w_vel")
    I_c = sel("i_c")
    TAU = sel("tau")

    if kv:                                  # Kelvin-Voigt static modes and residual (module docstring)
        K_ac = np.array([a.K_ac for a in actuators])
        Eta_s, F_r = sel("eta_s"), sel("f_r")
        G_s = modal.gamma[sta]
        X_a = W_g + G_s.T @ Eta_s + (R_res @ F_r if n_r else 0.0)
        F = K_ac[:, None] * (X_i - X_a)
    else:
        # the external gimbal torques' static share (SPEC 4.5): eta_s += Q_tau tau_ext, which moves the
        # strokes by X_tau tau_ext and so the force f = K_0 (x_i - Gamma^T eta - X_tau tau_ext)
        Eta_tau = part.Q_tau @ TAU if part.Q_tau is not None and part.Q_tau.size else np.zeros((part.static.size, N))
        X_tau = modal.gamma[part.static].T @ Eta_tau
        F = K_0 @ (X_i - W_g - X_tau)
        X_a = W_g + part.C_s @ F + X_tau
    Zd_dot = -Z_d / tau[:, None] + F / A_p[:, None]
    FB = k_fb[:, None] * X_a + k_d[:, None] * Zd_dot
    keep = np.ones(m)
    keep[list(broken)] = 0.0
    U = k_tm[:, None] * I_c - keep[:, None] * FB
    if loop_signals:
        U = U + sel("u_inj")
    Xi_dot = Q / A_p[:, None]
    Q_dot = Z_v
    Zv_dot = -(2 * z_v * w_v)[:, None] * Z_v - (w_v**2)[:, None] * Q + (k_v * w_v**2)[:, None] * U

    v_rows = [F]
    g = modal.gravity
    beta_rows = []
    loads = []
    if kv:
        w2_s = modal.omega[sta] ** 2
        rhs = modal.gamma[sta] @ F - w2_s[:, None] * Eta_s          # Gamma_s f - Omega_s^2 eta_s
        M_s = np.diag(structural_beta * w2_s)                       # beta Omega_s^2 (+ D_n,ss below)
    for i, e in enumerate(modal.engines):
        W_rel = W_eng[6 * i:6 * i + 3]
        W_abs = W_eng[6 * i + 3:6 * i + 6]
        W_rv = W_vel[3 * i:3 * i + 3]
        # engine slopes of the whole displacement: the static modes' share (loaded condensation, SPEC 4.5)
        if kv:
            pts, pbs = e.psi_tilde[:, sta], e.psi_beta[:, sta]
            L_rel, L_abs = (W_rel + pts @ Eta_s, W_abs + pbs @ Eta_s) if static_loaded else (W_rel, W_abs)
        else:
            pt_tau = e.psi_tilde[:, part.static] @ Eta_tau          # the static modes' share of tau_ext
            L_rel, L_abs = (W_rel, W_abs) if part.S_load is None else (
                W_rel + part.S_load[i, 0] @ F + pt_tau, W_abs + part.S_load[i, 1] @ F + e.psi_beta[:, part.static] @ Eta_tau)
        g_rel = -e.K_n @ L_rel - e.D_n @ W_rv
        g_abs = -gravity_stiffness(e.mass, g, e.r_cg) @ L_abs + TAU[3 * i:3 * i + 3]   # Eq. 27
        f_0 = -follower_thrust_stiffness(e.thrust, e.u0) @ L_abs                      # Eq. 30
        loads.append([g_rel, g_abs, f_0])
        if kv and static_loaded and n_s:
            rhs = rhs + pts.T @ g_rel + pbs.T @ g_abs + e.phi_0[:, sta].T @ f_0
            M_s = M_s + pts.T @ e.D_n @ pts
        elif kv and n_s:                      # unloaded static modes: tau_ext loads them all the same
            rhs = rhs + pbs.T @ TAU[3 * i:3 * i + 3]
        if kv:
            beta_xyz = W_rel + pts @ Eta_s + (S_res[i] @ F_r if S_res is not None else 0.0)
        else:
            beta_xyz = W_rel + part.S[i] @ F + pt_tau
        # gimbal-axis components: pinv(axes) = (A^T A)^-1 A^T is a left inverse of A = [a_pitch a_yaw],
        # so for a rotation in span(axes) (the roll about the third Cardan direction is locked, as in the
        # FE and multibody models) it gives the exact Cardan coordinates even for non-orthogonal axes; a
        # component outside the span is dropped by orthogonal projection.  For orthonormal axes (every
        # fem_models.hardware Engine) pinv(axes) = axes^T, the plain projection.
        beta_rows += [beta_xyz, np.linalg.pinv(e.axes) @ beta_xyz]
    extra = []
    if kv:
        Eta_s_dot = np.linalg.solve(M_s, rhs) if n_s else np.zeros((0, N))
        extra = [Eta_s_dot] + ([(F - F_r) / structural_beta] if n_r else [])
    for i, (e, (g_rel, g_abs, f_0)) in enumerate(zip(modal.engines, loads)):
        if kv and static_loaded and n_s:      # the gimbal damper on the static modes' rate
            g_rel = g_rel - e.D_n @ e.psi_tilde[:, sta] @ Eta_s_dot
        v_rows += [g_rel, g_abs, f_0]
    y_rows = [X_a, F, F / A_p[:, None], X_i] + beta_rows
    if loop_signals:
        y_rows.append(FB)
    Xdot = np.vstack([Xi_dot, Zd_dot, Q_dot, Zv_dot] + extra)
    Y = np.vstack(v_rows + y_rows)
    n_v = m + 9 * n_e
    return PortSystem(
        A=Xdot[:, :n_x], B=Xdot[:, n_x:], C=Y[:, :n_x], D=Y[:, n_x:],
        n_w=m + 9 * n_e, n_w_pos=m + 6 * n_e, n_v=n_v,
        n_ext_in=N - n_x - (m + 9 * n_e), n_ext_out=Y.shape[0] - n_v,
    )


def modal_maps(modal: ModalData, dyn: np.ndarray, part: Partition | None = None):
    """``E_in`` (J, n_v), ``E_pos`` (m + 6 n_e, J), ``E_vel`` (3 n_e, J) over the dynamic modes.

    With a loaded partition (SPEC 4.5) the position slopes are those of ``eta_d + eta_s`` with
    ``eta_s = -P eta_d`` (the force share is the port's): ``Gamma_out^T``, ``psi_d - psi_s P``; the
    velocity slopes are the dynamic modes' alone, ``psi_tilde_d`` (the quasi-static static modes have
    no rate, so the gimbal damper gives the symmetric ``D_eff`` of SPEC 4.5)."""
    G = modal.gamma[dyn]
    loaded = part is not None and part.condensation == "loaded" and part.static.size
    sta = part.static if loaded else None

    def out(x):                      # (3 or m, K) -> slope of the dynamic coordinates
        return x[:, dyn] - x[:, sta] @ part.P if loaded else x[:, dyn]

    ins, pos, vel = [G], [out(modal.gamma.T)], []
    for e in modal.engines:
        pt, pb, p0 = e.psi_tilde[:, dyn], e.psi_beta[:, dyn], e.phi_0[:, dyn]
        ins += [pt.T, pb.T, p0.T]
        pos += [out(e.psi_tilde), out(e.psi_beta)]
        vel += [pt]           # quasi-static static modes have no rate: D_n on the dynamic part only (SPEC 4.5)
    return np.hstack(ins), np.vstack(pos), np.vstack(vel)


def assemble_dense(omega, damping, E_in, E_pos, E_vel, port: PortSystem):
    """Dense ``(A, B, C, D)`` of the interconnection, states ``[x_p, eta, eta_dot]``."""
    J = omega.shape[0]
    n_wp = port.n_w_pos
    Cm = np.zeros((port.n_w, 2 * J))
    Cm[:n_wp, :J] = E_pos
    Cm[n_wp:, J:] = E_vel
    Am = np.block([[np.zeros((J, J)), np.eye(J)], [-np.diag(omega**2), -np.diag(damping)]])
    Bm = np.vstack([np.zeros((J, port.n_v)), E_in])
    nw, nv = port.n_w, port.n_v
    Bw, Be = port.B[:, :nw], port.B[:, nw:]
    Cv, Cy = port.C[:nv], port.C[nv:]
    Dvw, Dve = port.D[:nv, :nw], port.D[:nv, nw:]
    Dyw, Dye = port.D[nv:, :nw], port.D[nv:, nw:]
    A = np.block([[port.A, Bw @ Cm], [Bm @ Cv, Am + Bm @ Dvw @ Cm]])
    B = np.vstack([Be, Bm @ Dve])
    C = np.hstack([Cy, Dyw @ Cm])
    return A, B, C, Dye


def build_masv(modal: ModalData, actuators, cutoff_hz: float | None = None, *, residual: bool = True,
               zeta: float | None = None, condensation: str = "paper",
               structural_beta: float | None = None) -> MasvModel:
    """Assemble the MASV model of ``modal`` with the given actuators (SPEC 4.2).

    Parameters
    ----------
    modal : ModalData
        Modal data of engines + structure (SPEC 4.1).
    actuators : ActuatorParams, sequence or dict by actuator name
        Hydraulic parameters, one per actuator (or one for all).
    cutoff_hz : float or None
        Cutoff frequency ``f_c``, Hz: modes above it are static (paper Section 4). None keeps every
        mode dynamic.
    residual : bool
        Add the exact residual flexibility of the modes not in the data (SPEC 6.4), if present.
    zeta : float or None
        Override every modal damping ratio (default: the data's ``zeta``).
    condensation : {"paper", "loaded"}
        Static condensation of the modes above ``f_c``: the paper's Eqs. 52-61 (static modes
        unloaded) or SPEC 4.5's, with ``K_tilde`` (thrust, gravity, gimbal springs) on them.
    structural_beta : float or None
        ``beta`` (s) of the structure's ``C = beta K_struct`` (SPEC 4.4): the static modes and the
        residual are Kelvin-Voigt first-order states (module docstring, beyond the paper), exact for
        that damping.  None or 0: the paper's quasi-static static modes (Eqs. 52-61 / SPEC 4.5).

    Returns
    -------
    MasvModel
    """
    acts = _as_actuator_list(modal, actuators)
    part = partition_modes(modal, cutoff_hz, residual=residual, condensation=condensation)
    K_0 = effective_stiffness([a.K_ac for a in acts], part.C_s)
    dyn = part.dynamic
    omega = modal.omega[dyn]
    z = modal.zeta[dyn] if zeta is None else np.full(dyn.size, float(zeta))
    if np.any(z < 0):
        raise ValidationError("zeta", "modal damping must be >= 0")
    damping = 2 * z * omega
    if structural_beta is not None:
        if not np.isfinite(structural_beta) or structural_beta < 0:
            raise ValidationError("structural_beta", f"expected a finite beta >= 0 s, got {structural_beta!r}")
        if structural_beta == 0 or (part.static.size == 0 and not part.residual):
            structural_beta = None
    kv = structural_beta is not None
    loaded = kv and condensation == "loaded" and part.static.size > 0 and modal.n_engines > 0
    E_in, E_pos, E_vel = modal_maps(modal, dyn, None if kv else part)
    port = port_system(modal, acts, part, K_0, structural_beta=structural_beta, static_loaded=loaded)
    A, B, C, D = assemble_dense(omega, damping, E_in, E_pos, E_vel, port)
    names = modal.actuator_names
    states = [signals.actuator_signal(q, a) for q in signals.ACTUATOR_STATES for a in names]
    if kv:
        states += [signals.modal_state(int(k)) for k in part.static]
        states += [signals.actuator_signal("f_res", a) for a in names][:port.A.shape[0] - 4 * len(names) - part.static.size]
    states += [signals.modal_state(int(k)) for k in dyn] + [signals.modal_state(int(k), True) for k in dyn]
    ss = control.ss(A, B, C, D, states=states,
                    inputs=signals.input_names(names, modal.engine_names),
                    outputs=signals.output_names(names, modal.engine_names), name="masv")
    return MasvModel(modal, acts, part, K_0, omega, damping, E_in, E_pos, E_vel, port, ss, structural_beta, loaded)


def loop_port(model: MasvModel, actuator: int) -> PortSystem:
    """Port part with actuator ``actuator``'s valve loop broken and loop signals exposed."""
    return port_system(model.modal, model.actuators, model.partition, model.K_0,
                       loop_signals=True, broken=(actuator,), structural_beta=model.structural_beta,
                       static_loaded=model.static_loaded)
