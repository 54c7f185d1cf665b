"""Full linearisation of the Exudyn TVC model: ODE2 + ODE1 states in the constraint null space.

Exudyn's ``ComputeLinearizedSystem`` / ``ComputeODE2Eigenvalues`` ignore ODE1 coordinates (the
actuator states) AND omit the constraint geometric stiffness ``d(C_q^T lambda)/dq``, which for a
hanging engine carries the whole gravity pendulum stiffness ``m g h`` (the joint reaction) and in hot
fire the ~1.9 MN thrust reaction.  This module linearises by central differences of the solver
functions instead:

Exudyn's equations (sign checked on a hanging rigid pendulum: at rest ``F + C_q^T lambda = 0``)::

    M(q) q'' = F(q, q', y, t) + C_q(q)^T lambda,      C(q) = 0,      y' = G(q, q', y, i_c, t)

with ``q`` the ODE2 coordinates (floating-frame node, modal coordinates, engine nodes; with the
linear structure body of :mod:`multibody.linear_body` its patch nodes and generic node instead of
the first two: the same eigenvalues, the coordinates being a linear change of each other), ``y`` the
ODE1 actuator states and ``lambda`` the joint reactions.  About the static equilibrium
``(q0, y0, lambda0)`` and with ``q = q0 + N z``, ``N`` an orthonormal basis of ``null(C_q(q0))``::

    N^T M N z'' + N^T D N z' + N^T (K - H) N z = N^T F_y y
    y' = G_q N z + G_v N z' + G_y y + G_u i_c
    K = -dF/dq,  D = -dF/dq',  H = d(C_q^T lambda0)/dq,  F_y = dF/dy

(``-H`` is the geometric stiffness of the constraint reaction).  ``M`` and ``C_q`` come from Exudyn's
``MainSolverStatic.ComputeMassMatrix`` / ``ComputeJacobianAE``; ``F`` from ``ComputeODE2RHS`` and
``G`` from ``MainSolverImplicitSecondOrder.ComputeODE1RHS``.  Outputs (names of :mod:`masv.signals`)
are differentiated the same way from the Exudyn item outputs.

The static equilibrium is solved with the actuators frozen (``x_i = 0``, springs ``K_ac``) under
gravity and thrust; the DPF state is set to its steady value ``z_d = tau_d f0 / A_p``.  The actuator
equations are linear, so this choice of ``x_i`` does not change the Jacobians.

The linearisation point: ``point="reference"`` (what the verification compares)
takes every Jacobian at the reference configuration ``q = 0`` (the undeformed geometry MASV and
its FE modes are built on) with the preload of the loaded equilibrium, i.e. its joint reactions
``lambda0`` in ``H`` and the loads themselves in ``K = -dF/dq``.  That is the linearisation SPEC 4.2
assumes: the load terms of ``K_tilde`` (gravity torque on the engine, follower thrust at the gimbal,
gimbal springs) are the loads' stiffness at the reference geometry.  ``point="equilibrium"``
linearises about the loaded static equilibrium ``q0`` instead (gravity sag and thrust deflection
of the structure, the engines and the actuator lines of action moved, the frozen actuators carrying
their preload forces ``f0`` with its geometric stiffness ``~ f0 / L``), terms SPEC 4.2 does not have.
Their difference from the reference linearisation is linear in the loads (the deformation and ``f0``
are), vanishes without loads, and is measured and reported separately by the verification
("preload effect"), never mixed into the MASV comparison.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla

import exudyn as exu

from masv import signals as sig
from masv.validation import ValidationError

from .exudyn_model import ExudynTVCModel
from .hydraulics import actuator_force

_CUR = exu.ConfigurationType.Current


class _Quiet:
    def __enter__(self):
        self.old = exu.config.printToConsole
        exu.config.printToConsole = False

    def __exit__(self, *exc):
        exu.config.printToConsole = self.old


def static_equilibrium(model: ExudynTVCModel, tolerance: float = 1e-10, max_iterations: int = 8,
                       eps_q: float = 1e-7) -> dict:
    """Static equilibrium with the actuators frozen (``x_i = 0``: springs ``K_ac``) under gravity and
    thrust, by Newton on ``[F(q) + C_q^T lambda, C(q)] = 0`` with a central-difference Jacobian
    (Exudyn's static solver treats the ODE1 actuator states as equations ``y' = 0`` and diverges).
    The result becomes the initial and current state of ``model.mbs``.

    Returns ``{"q0", "lambda0", "y0", "residual", "iterations"}``; stored in
    ``model.metadata["equilibrium"]``.
    """
    mbs = model.mbs
    sd = mbs.systemData
    free = model.metadata.get("boundary") == "free"
    hw = model.hardware
    if free and (np.any(hw.gravity) or any(e.thrust for e in hw.engines)):
        raise ValidationError("loads", "a free (flight) vehicle under gravity or thrust has no static equilibrium: it "
                              "accelerates; the linear checks need zero gravity and thrust on a free structure")
    ev = _Evaluator(model, reset=True)
    n2, na = ev.n2, ev.na
    q = np.zeros(n2)
    lam = np.zeros(na)
    y = np.zeros(ev.n1)
    ev.set(q, np.zeros(n2), y, lam)
    scale = None
    for it in range(max_iterations + 1):
        ev.set(q=q)
        Cq = ev.Cq()
        F = ev.F()
        lam = np.linalg.lstsq(Cq.T, -F, rcond=None)[0]    # reactions: F + C_q^T lambda in null(C_q)^T
        r = F + Cq.T @ lam
        if scale is None:
            scale = max(np.linalg.norm(F), 1.0)
        if np.linalg.norm(r) <= tolerance * scale:
            break
        if free:
            break        # unloaded free vehicle: the reference is the equilibrium (r is round-off), K is singular
        if it == max_iterations and np.linalg.norm(r) <= 1e-6 * scale:
            break      # round-off floor (very stiff actuators): accept, residual is recorded
        if it == max_iterations:
            raise RuntimeError(f"static equilibrium: no convergence, residual {np.linalg.norm(r):.3e} N")
        N = sla.null_space(Cq, rcond=1e-10)
        Kt = np.zeros((n2, N.shape[1]))
        for k in range(N.shape[1]):
            cols = []
            for s in (+1, -1):
                ev.set(q=q + s * eps_q * N[:, k])
                cols.append(ev.F() + ev.Cq().T @ lam)
            Kt[:, k] = (cols[0] - cols[1]) / (2 * eps_q)
        dz = np.linalg.solve(N.T @ Kt, -(N.T @ r))
        q = q + N @ dz
        # return to the constraint manifold (joint equations are nearly linear here)
        for _ in range(3):
            ev.set(q=q)
            c = ev.C()
            if np.linalg.norm(c) < 1e-14:
                break
            q = q - np.linalg.lstsq(ev.Cq(), c, rcond=None)[0]
    ev.set(q=q, lam=lam)
    for name, it_ in model.actuators.items():
        x_a = mbs.GetObjectOutput(it_.connector, exu.OutputVariableType.Distance) - it_.reference_length
        f0 = actuator_force(it_.params, 0.0, x_a)      # x_i = 0: the frozen actuator is a spring
        i0 = mbs.GetNodeODE1Index(it_.ode1_node)
        y[i0 + 1] = it_.params.tau_d * f0 / it_.params.A_p
    for cfg in (exu.ConfigurationType.Initial, _CUR):
        sd.SetODE2Coordinates(q, cfg)
        sd.SetODE2Coordinates_t(np.zeros_like(q), cfg)
        sd.SetODE1Coordinates(y, cfg)
        sd.SetAECoordinates(lam, cfg)
    eq = {"q0": q, "lambda0": lam, "y0": y, "residual": float(np.linalg.norm(r)), "iterations": it}
    model.metadata["equilibrium"] = eq
    return eq


@dataclass
class LinearizedParts:
    """Pieces of the linearisation (all in the constraint null space coordinates ``z``)."""

    M: np.ndarray        # (nz, nz)
    K: np.ndarray        # incl. constraint geometric stiffness
    K_no_geometric: np.ndarray
    D: np.ndarray
    F_y: np.ndarray      # (nz, n1)
    G_z: np.ndarray      # (n1, nz)
    G_zdot: np.ndarray
    G_y: np.ndarray      # (n1, n1)
    G_u: np.ndarray      # (n1, m)
    C_z: np.ndarray      # (ny, nz) output sensitivities
    C_y: np.ndarray      # (ny, n1)
    N: np.ndarray        # (n2, nz) null-space basis
    output_names: list
    input_names: list
    ode1_order: np.ndarray   # ODE1 index of x_i|z_d|Q|z_v[act], SPEC quantity-major order
    ode1_names: list


class _Evaluator:
    def __init__(self, model: ExudynTVCModel, reset: bool = False):
        self.model = model
        mbs = model.mbs
        ss = exu.SimulationSettings()
        ss.solution.file.write = False      # InitializeSolver would open solution/ in the CWD
        self.S = exu.MainSolverStatic()
        self.D = exu.MainSolverImplicitSecondOrder()
        sd = mbs.systemData
        if reset:
            for cfg in (exu.ConfigurationType.Initial, _CUR):
                sd.SetODE2Coordinates(np.zeros(sd.ODE2Size()), cfg)
                sd.SetODE2Coordinates_t(np.zeros(sd.ODE2Size()), cfg)
                sd.SetODE1Coordinates(np.zeros(sd.ODE1Size()), cfg)
                sd.SetAECoordinates(np.zeros(sd.AEsize()), cfg)
        q, v, y, lam = (np.array(sd.GetODE2Coordinates(_CUR)), np.array(sd.GetODE2Coordinates_t(_CUR)),
                        np.array(sd.GetODE1Coordinates(_CUR)), np.array(sd.GetAECoordinates(_CUR)))
        with _Quiet():
            self.S.InitializeSolver(mbs, ss)
            self.D.InitializeSolver(mbs, ss)
        self.n2, self.n1, self.na = self.S.GetODE2size(), self.S.GetODE1size(), self.S.GetAEsize()
        self.set(q, v, y, lam)

    def set(self, q=None, v=None, y=None, lam=None):
        sd = self.model.mbs.systemData
        if q is not None:
            sd.SetODE2Coordinates(q, _CUR)
        if v is not None:
            sd.SetODE2Coordinates_t(v, _CUR)
        if y is not None:
            sd.SetODE1Coordinates(y, _CUR)
        if lam is not None:
            sd.SetAECoordinates(lam, _CUR)

    def F(self):
        self.D.ComputeODE2RHS(self.model.mbs)
        return np.array(self.D.GetSystemResidual())[: self.n2].copy()

    def G(self):
        self.D.ComputeODE1RHS(self.model.mbs)
        return np.array(self.D.GetSystemResidual())[self.n2: self.n2 + self.n1].copy()

    def Cq(self):
        self.S.ComputeJacobianODE2RHS(self.model.mbs, 0.0, 0.0, 0.0, 0)   # zero the system Jacobian
        self.S.ComputeJacobianAE(self.model.mbs, 1.0, 0.0, 1.0, False)
        J = np.array(self.S.GetSystemJacobian())
        o = self.n2 + self.n1
        return J[o: o + self.na, : self.n2].copy()

    def C(self):
        self.S.ComputeAlgebraicEquations(self.model.mbs, False)
        return np.array(self.S.GetSystemResidual())[self.n2 + self.n1: self.n2 + self.n1 + self.na].copy()

    def M(self):
        self.S.ComputeMassMatrix(self.model.mbs)
        return np.array(self.S.GetSystemMassMatrix()).copy()


def _outputs(model: ExudynTVCModel) -> tuple[list, np.ndarray]:
    mbs = model.mbs
    names, vals = [], []
    xa, xi = {}, {}
    for n, it in model.actuators.items():
        xa[n] = mbs.GetObjectOutput(it.connector, exu.OutputVariableType.Distance) - it.reference_length
        xi[n] = mbs.GetNodeOutput(it.ode1_node, exu.OutputVariableType.Coordinates)[0]
    acts = list(model.actuators)
    for q in sig.ACTUATOR_OUTPUTS:
        for n in acts:
            p = model.actuators[n].params
            f = actuator_force(p, xi[n], xa[n])
            names.append(sig.actuator_signal(q, n))
            vals.append({"x_a": xa[n], "f": f, "dP": f / p.A_p, "x_i": xi[n]}[q])
    for e, it in model.engines.items():
        rot = np.asarray(mbs.GetObjectOutput(it.joint, exu.OutputVariableType.Rotation))
        pitch, yaw = rot[0], rot[1]
        b = it.axes @ np.array([pitch, yaw])
        for c, v in zip(sig.AXES + sig.GIMBAL_AXES, (b[0], b[1], b[2], pitch, yaw)):
            names.append(sig.beta(e, c))
            vals.append(v)
    return names, np.array(vals, float)


#: Linearisation points of :func:`linearized_parts` (module docstring).
POINTS = ("reference", "equilibrium")


def linearized_parts(model: ExudynTVCModel, eps_q: float = 1e-7, eps_v: float = 1e-5,
                     eps_y: float | None = None, recompute_equilibrium: bool = True,
                     point: str = "reference") -> LinearizedParts:
    """Central-difference linearisation (module docstring) at ``point``: ``"reference"`` (undeformed
    geometry ``q = 0`` with the equilibrium's preload: joint reactions and loads) or
    ``"equilibrium"`` (the loaded static equilibrium ``q0``)."""
    if point not in POINTS:
        raise ValueError(f"point: expected one of {POINTS}, got {point!r}")
    eq = static_equilibrium(model) if recompute_equilibrium or "equilibrium" not in model.metadata \
        else model.metadata["equilibrium"]
    q0, lam0, y0 = eq["q0"], eq["lambda0"], eq["y0"]
    if point == "reference":
        q0 = np.zeros_like(q0)
    ev = _Evaluator(model)
    n2, n1 = ev.n2, ev.n1
    v0 = np.zeros(n2)
    ev.set(q0, v0, y0, lam0)
    Cq0 = ev.Cq()
    Mfull = ev.M()
    N = sla.null_space(Cq0, rcond=1e-10)
    names, _ = _outputs(model)
    ny = len(names)

    K = np.zeros((n2, n2)); Gq = np.zeros((n1, n2)); Cqo = np.zeros((ny, n2))
    dCq = np.zeros((n2, ev.na, n2))          # d C_q / d q_k: H = d(C_q^T lambda)/dq for any lambda
    for k in range(n2):
        res = []
        for s in (+1, -1):
            q = q0.copy(); q[k] += s * eps_q
            ev.set(q=q)
            res.append((ev.F(), ev.Cq(), ev.G(), _outputs(model)[1]))
        K[:, k] = -(res[0][0] - res[1][0]) / (2 * eps_q)
        dCq[k] = (res[0][1] - res[1][1]) / (2 * eps_q)
        Gq[:, k] = (res[0][2] - res[1][2]) / (2 * eps_q)
        Cqo[:, k] = (res[0][3] - res[1][3]) / (2 * eps_q)
    ev.set(q=q0)
    if point == "reference" and not gimbal_blocks(model):
        lam0 = engine_load_reactions(model, ev.F(), Cq0)
    H = np.einsum("kaj,a->jk", dCq, lam0)
    D = np.zeros((n2, n2)); Gv = np.zeros((n1, n2))
    for k in range(n2):
        res = []
        for s in (+1, -1):
            v = v0.copy(); v[k] += s * eps_v
            ev.set(v=v)
            res.append((ev.F(), ev.G()))
        D[:, k] = -(res[0][0] - res[1][0]) / (2 * eps_v)
        Gv[:, k] = (res[0][1] - res[1][1]) / (2 * eps_v)
    ev.set(v=v0)
    # ODE1 perturbations: scale per state kind so that each perturbation is a small physical change
    Fy = np.zeros((n2, n1)); Gy = np.zeros((n1, n1)); Cyo = np.zeros((ny, n1))
    for k in range(n1):
        h = eps_y if eps_y is not None else max(1e-6 * abs(y0[k]), 1e-7)
        res = []
        for s in (+1, -1):
            y = y0.copy(); y[k] += s * h
            ev.set(y=y)
            res.append((ev.F(), ev.G(), _outputs(model)[1]))
        Fy[:, k] = (res[0][0] - res[1][0]) / (2 * h)
        Gy[:, k] = (res[0][1] - res[1][1]) / (2 * h)
        Cyo[:, k] = (res[0][2] - res[1][2]) / (2 * h)
    ev.set(y=y0)
    # inputs: the ODE1 right-hand side is affine in i_c; difference with a unit command
    acts = list(model.actuators)
    Gu = np.zeros((n1, len(acts)))
    saved = dict(model.commands)
    try:
        G0 = ev.G()
        for j, a in enumerate(acts):
            model.commands[a] = lambda t: 1.0
            Gu[:, j] = ev.G() - G0
            model.commands[a] = saved[a]
    finally:
        model.commands.update(saved)
    order, onames = [], []
    for qi, qn in enumerate(sig.ACTUATOR_STATES):
        for a in acts:
            order.append(model.mbs.GetNodeODE1Index(model.actuators[a].ode1_node) + qi)
            onames.append(sig.actuator_signal(qn, a))
    order = np.array(order, int)
    Keff = K - H
    return LinearizedParts(
        M=N.T @ Mfull @ N, K=N.T @ Keff @ N, K_no_geometric=N.T @ K @ N, D=N.T @ D @ N,
        F_y=N.T @ Fy[:, order], G_z=Gq[order] @ N, G_zdot=Gv[order] @ N, G_y=Gy[np.ix_(order, order)],
        G_u=Gu[order], C_z=Cqo @ N, C_y=Cyo[:, order], N=N, output_names=names,
        input_names=[sig.command(a) for a in acts], ode1_order=order, ode1_names=onames)


def engine_rows(model: ExudynTVCModel) -> np.ndarray:
    """ODE2 coordinate indices of the engines' rigid-body nodes (6 each, Rxyz)."""
    mbs = model.mbs
    return np.concatenate([mbs.GetNodeODE2Index(e.node) + np.arange(6) for e in model.engines.values()]
                          ) if model.engines else np.zeros(0, int)


def gimbal_blocks(model: ExudynTVCModel) -> bool:
    """Whether an engine sits on a gimbal block (``EngineItems.host`` another body, a Green Run
    element): the loads then reach the structure through the block and its bearing, which the engine
    rows alone do not describe, so the loaded equilibrium's reactions are used there, as before."""
    return any(e.host is not None and e.host != e.body for e in model.engines.values())


def engine_load_reactions(model: ExudynTVCModel, F0: np.ndarray, Cq: np.ndarray) -> np.ndarray:
    """Joint reactions ``lambda`` that carry each engine's own loads (gravity, thrust) into the
    gimbal at the reference configuration: the engine rows of ``F(0) + C_q^T lambda = 0`` solved for
    ``lambda`` (least squares: the load torques about the free gimbal axes are no reaction's).

    That is the preload of SPEC 4.2's linearisation: the gravity torque ``m [g]x [r]x`` on the engine
    about its gimbal and the follower thrust at the gimbal, with the actuators and the gimbal spring
    unloaded; the joint's geometric stiffness ``d(C_q^T lambda)/dq`` then moves Exudyn's gravity and
    thrust stiffness from its node to the gimbal exactly.  The loaded equilibrium's reactions differ
    by the share of the engine's weight the actuators carry once the structure has deformed (and by
    the rotation of the joint frame): on a compliant structure with a gimbal spring that share is not
    small (4e-4 of the spring modes on the single engine with E x 0.01), and it belongs to the
    equilibrium linearisation (``point="equilibrium"``), with the actuator preload's own geometric
    stiffness, not to the reference one."""
    rows = engine_rows(model)
    if not rows.size or not np.any(F0[rows]):
        return np.zeros(Cq.shape[0])
    return np.linalg.lstsq(Cq[:, rows].T, -F0[rows], rcond=None)[0]


def state_matrices(parts: LinearizedParts) -> tuple:
    """``(A, B, C, D, state_names)`` for the state ``[x_i, z_d, Q, z_v (per actuator), z, z_dot]``."""
    n1 = parts.G_y.shape[0]
    nz = parts.M.shape[0]
    Minv = np.linalg.inv(parts.M)
    A = np.zeros((n1 + 2 * nz, n1 + 2 * nz))
    A[:n1, :n1] = parts.G_y
    A[:n1, n1:n1 + nz] = parts.G_z
    A[:n1, n1 + nz:] = parts.G_zdot
    A[n1:n1 + nz, n1 + nz:] = np.eye(nz)
    A[n1 + nz:, :n1] = Minv @ parts.F_y
    A[n1 + nz:, n1:n1 + nz] = -Minv @ parts.K
    A[n1 + nz:, n1 + nz:] = -Minv @ parts.D
    B = np.zeros((A.shape[0], parts.G_u.shape[1]))
    B[:n1] = parts.G_u
    C = np.hstack([parts.C_y, parts.C_z, np.zeros_like(parts.C_z)])
    Dm = np.zeros((C.shape[0], B.shape[1]))
    names = list(parts.ode1_names) + [f"z[{k}]" for k in range(nz)] + [f"z_dot[{k}]" for k in range(nz)]
    return A, B, C, Dm, names


def state_space(parts: LinearizedParts):
    """The named ``control.StateSpace`` of :func:`state_matrices`: inputs ``i_c[act]``, outputs as
    :func:`masv.signals.output_names`, states ``x_i|z_d|Q|z_v[act]`` then ``z[k]``, ``z_dot[k]``
    (constraint null-space coordinates)."""
    import control
    A, B, C, D, names = state_matrices(parts)
    return control.ss(A, B, C, D, inputs=parts.input_names, outputs=parts.output_names, states=names,
                      name="exudyn")


def linearize(model: ExudynTVCModel, **kwargs):
    """Linear state-space model (``control.StateSpace``) of the Exudyn model about its static
    equilibrium (:func:`state_space` of :func:`linearized_parts`)."""
    return state_space(linearized_parts(model, **kwargs))


def spring_eigenfrequencies_hz(model: ExudynTVCModel, n: int | None = None, parts: LinearizedParts | None = None):
    """Undamped eigenfrequencies (Hz, ascending) with the actuators frozen (``x_i = 0``: springs
    ``K_ac``), about the static equilibrium under gravity and thrust, including the constraint
    geometric stiffness.  (``mbs.ComputeODE2Eigenvalues`` gives the same system WITHOUT the
    geometric stiffness; see :func:`exudyn_ode2_eigenfrequencies_hz`.)"""
    parts = parts or linearized_parts(model)
    w2 = np.sort(np.real(sla.eigvals(parts.K, parts.M)))
    f = np.sqrt(np.abs(w2)) * np.sign(w2) / (2 * np.pi)
    return f if n is None else f[:n]


def exudyn_ode2_eigenfrequencies_hz(model: ExudynTVCModel, n: int | None = None):
    """Exudyn's own ``ComputeODE2Eigenvalues`` (constraints projected out, ODE1 ignored, no
    constraint geometric stiffness) at the current state, Hz."""
    ss = exu.SimulationSettings()
    ss.solution.file.write = False
    with _Quiet():
        ev = model.mbs.ComputeODE2Eigenvalues(ss, useSparseSolver=False, numberOfEigenvalues=0,
                                              convert2Frequencies=True, useAbsoluteValues=True)
    f = np.sort(np.asarray(ev[0]))
    return f if n is None else f[:n]


def static_load_compliance(model: ExudynTVCModel, parts: LinearizedParts | None = None) -> dict:
    """Inertia-relieved elastic stroke compliance of the reduced (Craig-Bampton) model (V7).

    What is computed: the ODE2 system linearised about the static equilibrium (null-space
    coordinates ``z``, with gravity/thrust geometric stiffness) with the actuators removed
    (``K_z`` minus the actuator springs ``K_ac g_j g_j^T``, ``g_j = dx_a,j/dz``, and minus the gimbal
    springs ``B_e^T K_n,e B_e``, ``B_e = d theta_rel,e / dz``: the gimbals free, as Eq. 52); its modes
    ``(M_z, K_s)`` split into the rigid set (the gimbal rotations: the ``2 n_e`` lowest, near-zero
    frequency) and the elastic set.  Then, with ``gamma_k = phi_k^T g`` (m per mode,
    mass-normalised ``phi``):

    - ``C``: ``sum_{elastic k} gamma_k gamma_k^T / omega_k^2`` (m x m, m/N): stroke per unit
      actuator force pair, inertia relieved (the rigid gimbal modes carry no elastic stroke).  Its
      diagonal inverse is the load stiffness ``K_L`` estimate of paper Eq. 52 with all elastic modes
      static.
    - ``C_locked``: the static compliance with the gimbal angles held (the ``beta.pitch|yaw`` output
      rows as constraints): ``g^T P K_s^-1 P^T g`` on the constrained subspace.
    Also returns the elastic frequencies (Hz) and ``gamma`` (K x m).  Gravity/thrust stiffening is
    included in both (it is small on the elastic modes).
    """
    parts = parts or linearized_parts(model)
    acts = list(model.actuators)
    idx = [parts.output_names.index(sig.actuator_signal("x_a", a)) for a in acts]
    g = parts.C_z[idx].T                   # (nz, m): dx_a/dz
    Kac = np.array([model.actuators[a].params.K_ac for a in acts])
    Ks = parts.K - g @ np.diag(Kac) @ g.T
    for e, it in model.engines.items():      # the gimbal springs K_n: Eq. 52 is the structure's compliance
        K_n = np.asarray(model.hardware.engine(e).K_n, float)
        if K_n.any():
            Br = parts.C_z[[parts.output_names.index(sig.beta(e, c)) for c in sig.AXES]]   # d theta_rel / dz
            Ks = Ks - Br.T @ K_n @ Br
    Ks = 0.5 * (Ks + Ks.T)
    Mz = 0.5 * (parts.M + parts.M.T)
    w2, V = sla.eigh(Ks, Mz)
    n_rigid = model.metadata.get("n_rigid", 2 * len(model.engines))   # free vehicle: + 6 rigid-body modes
    n_body = n_rigid - 2 * len(model.engines)
    gam = V.T @ g
    el = slice(n_rigid, None)
    C = (gam[el].T / w2[el]) @ gam[el]
    # gimbals locked
    bidx = [parts.output_names.index(sig.beta(e, c)) for e in model.engines for c in sig.GIMBAL_AXES]
    Bl = parts.C_z[bidx]
    T = sla.null_space(Bl)
    if n_body == 0:
        C_locked = (g.T @ T) @ np.linalg.solve(T.T @ Ks @ T, T.T @ g)
    else:       # free vehicle, gimbals locked: still 6 rigid-body modes; inertia relief (modal sum)
        wl, Vl = sla.eigh(T.T @ Ks @ T, T.T @ Mz @ T)
        gl = Vl[:, n_body:].T @ (T.T @ g)
        C_locked = (gl.T / wl[n_body:]) @ gl
    return {"C": C, "C_locked": C_locked, "K_L": 1.0 / np.diag(C), "K_L_locked": 1.0 / np.diag(C_locked),
            "rigid_frequencies_hz": np.sqrt(np.abs(w2[:n_rigid])) / (2 * np.pi),
            "elastic_frequencies_hz": np.sqrt(np.abs(w2[el])) / (2 * np.pi), "gamma": gam, "actuators": acts}
