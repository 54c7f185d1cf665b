"""Assembled FE system: structure + rigid engines on 2-DoF gimbals + actuator stroke rows (SPEC 6.3).

Independent coordinates ``q`` (in this order):

1. free structure DoFs (not clamped; with rigid patches also not slaved), in mesh DoF order;
2. with ``patch_model = "rigid"``: 6 master DoFs ``[u_P; theta_P]`` per gimbal / attach patch;
3. two gimbal angles ``beta_e = (pitch, yaw)`` per engine.

The structure displacement is ``u_s = S q`` (clamp rows zero: a Dirichlet clamp on the node set;
slaved patch nodes ``u_i = u_P + theta_P x d_i``).  Each patch P has a map ``W_P`` (6 x nq) to its
point motion ``[u_P; theta_P]`` (master selection, or RBE3 rows times S).  Engine e (rigid body
attached at its gimbal patch G):

    u_G = W_G[:3] q,    theta_e = W_G[3:] q + [a1 a2] beta_e,

and its 6x6 rigid mass about the gimbal ``[[m I, -m [r]x], [m [r]x, I_G]]`` (``r`` the cg offset)
enters ``M = S^T M_s S + sum_e T_e^T M_e T_e`` exactly (no penalty).  ``K = S^T K_s S`` (the
structure's alone: the gimbal angles carry no stiffness, hence two zero-frequency modes per engine).

Actuator j (structure point a on patch A, engine point b on engine e):
``s_j = p_j . (u_b - u_a)``, ``u_b = u_G + theta_e x (b - G)``, ``u_a = W_A[:3] q``; ``B`` (nq x m)
holds the rows as columns (the generalised force of actuator force f_j is ``B[:, j] f_j``).

Boundary (``hardware.boundary``, SPEC 6.1): ``"clamped"`` (test stand) fixes the node set
``"clamp"``; ``"free"`` (flight) fixes nothing: the same node set becomes the *interface* to the
rest of the vehicle, a rigid fitting with 6 master DoFs ``[u_I; theta_I]`` at its weighted centroid
(placed after the other patches' masters), carrying the optional payload's 6x6 rigid mass through
``W_I`` exactly like an engine.  Then ``K`` has ``6 + 2 n_e`` zero eigenvalues (the vehicle's
rigid-body modes besides the gimbal modes): :attr:`FESystem.n_rigid`, :func:`rigid_body_motion`.

Gravity / follower-thrust stiffness (SPEC 4.2 ``K_tilde`` in physical coordinates, with the rows
``psi_beta = theta_e``, ``psi_tilde = [a1 a2] beta``, ``phi_0 = u_G``):
``K_geo = sum_e [psi_tilde^T K_n psi_tilde - m psi_beta^T [g]x [r]x psi_beta + F_T phi_0^T [u0]x psi_beta]``.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp

from masv.physics import follower_thrust_stiffness, gravity_stiffness, skew
from masv.validation import ValidationError

from .hardware import Hardware, MassProperties, engine_mass_properties
from .mesh import StructureMesh
from .patches import rbe3_rows, rigid_slave_blocks


@dataclass(frozen=True)
class EngineRows:
    """Rows (3, nq) of one engine in the independent coordinates, plus its rigid-body data."""

    name: str
    phi_0: sp.csr_matrix      # gimbal translation u_G
    psi_0: sp.csr_matrix      # structure-side gimbal rotation theta_G
    psi_beta: sp.csr_matrix   # absolute engine rotation theta_e
    psi_tilde: sp.csr_matrix  # relative rotation [a1 a2] beta
    beta_index: np.ndarray    # (2,) positions of (pitch, yaw) in q
    mass_properties: MassProperties
    gimbal: np.ndarray
    axes: np.ndarray
    thrust: float
    u0: np.ndarray
    K_n: np.ndarray
    D_n: np.ndarray


@dataclass(frozen=True)
class FESystem:
    """Engines + structure in independent coordinates (module docstring)."""

    M: sp.csr_matrix
    K: sp.csr_matrix
    B: np.ndarray
    S: sp.csr_matrix
    engines: tuple
    actuator_names: tuple
    actuator_engine: tuple
    patch_model: str
    mesh: StructureMesh
    hardware: Hardware
    n_free: int
    provenance: dict = field(default_factory=dict)
    #: "clamped" or "free" (module docstring)
    boundary: str = "clamped"
    #: free: positions in q of the interface's 6 master DoFs [u_I; theta_I]; clamped: empty
    interface_index: np.ndarray = field(default_factory=lambda: np.zeros(0, int))
    #: free: the interface's reference point (its weighted centroid), m
    interface_point: np.ndarray | None = None

    @property
    def n_rigid(self) -> int:
        """Zero-frequency modes of ``K``: 2 per engine (gimbals), plus 6 for a free structure."""
        return 2 * len(self.engines) + (6 if self.boundary == "free" else 0)

    @property
    def n_dofs(self) -> int:
        return self.M.shape[0]

    @property
    def beta_index(self) -> np.ndarray:
        return np.concatenate([e.beta_index for e in self.engines])

    def engine(self, name: str) -> EngineRows:
        for e in self.engines:
            if e.name == name:
                return e
        raise ValidationError("engine", f"unknown engine {name!r}; engines: {[e.name for e in self.engines]}")

    def load_stiffness(self, gravity=None) -> sp.csr_matrix:
        """Gravity, follower-thrust and gimbal-spring stiffness ``K_geo`` (nq x nq, not symmetric)."""
        g = np.asarray(self.hardware.gravity if gravity is None else gravity, float)
        Kg = sp.csr_matrix((self.n_dofs, self.n_dofs))
        for e in self.engines:
            mp = e.mass_properties
            Kg = Kg + e.psi_tilde.T @ sp.csr_matrix(e.K_n) @ e.psi_tilde
            Kg = Kg + e.psi_beta.T @ sp.csr_matrix(gravity_stiffness(mp.mass, g, mp.cg)) @ e.psi_beta  # Eq. 27
            if e.thrust:
                Kg = Kg + e.phi_0.T @ sp.csr_matrix(follower_thrust_stiffness(e.thrust, e.u0)) @ e.psi_beta  # Eq. 30
        return Kg.tocsr()

    def stiffness(self, *, actuator_stiffness=None, loads: bool = True) -> sp.csr_matrix:
        """``K + B diag(K_ac) B^T (+ K_geo)``: the "full FEM" with actuators as springs (V6).

        ``actuator_stiffness``: (m,) N/m, default each actuator's ``params.K_ac``.
        """
        if actuator_stiffness is None:
            actuator_stiffness = [a.params.K_ac for a in self.hardware.actuators]
        k = np.asarray(actuator_stiffness, float)
        Bs = sp.csr_matrix(self.B)
        Kt = self.K + Bs @ sp.diags(k) @ Bs.T
        if loads:
            Kt = Kt + self.load_stiffness()
        return Kt.tocsr()

    def structure_displacement(self, q) -> np.ndarray:
        """Mesh node displacements (n, 3) of the coordinates ``q`` (nq,)."""
        return (self.S @ np.asarray(q, float)).reshape(-1, 3)


def assemble_system(mesh: StructureMesh, hardware: Hardware, *, patch_model: str | None = None) -> FESystem:
    """Couple ``mesh`` with the engines and actuators of ``hardware`` (module docstring).

    ``patch_model``: "rigid" or "rbe3"; default ``hardware.structure.patch_model`` (else "rigid").
    """
    if patch_model is None:
        patch_model = hardware.structure.patch_model if hardware.structure is not None else "rigid"
    if patch_model not in ("rigid", "rbe3"):
        raise ValidationError("patch_model", f"expected 'rigid' or 'rbe3', got {patch_model!r}")
    single = mesh.provenance.get("single_grid_interfaces", "none")
    if patch_model == "rbe3" and single != "none":
        # a single grid's 6 DoF ride on a triad of nodes that only a rigid fitting reproduces exactly
        raise ValidationError("patch_model", f"single-grid interfaces ({single}) need the rigid patch model, got 'rbe3'")
    boundary = hardware.boundary
    if boundary == "free" and patch_model != "rigid":
        raise ValidationError("patch_model", f"a free structure needs the rigid patch model, got {patch_model!r}")
    P = mesh.nodes
    n3 = mesh.n_dofs
    clamp = mesh.node_set("clamp")
    patch_names = [f"gimbal:{e.name}" for e in hardware.engines] + [f"attach:{a.name}" for a in hardware.actuators]
    for a in hardware.actuators:
        hardware.engine(a.engine)  # unknown engine -> ValidationError
    patches = {name: mesh.node_set(name) for name in patch_names}
    owner = {}
    for name, ns in [("clamp", clamp)] + list(patches.items()):
        for i in ns.nodes:
            if int(i) in owner:
                raise ValidationError(f"node_sets[{name}]", f"overlapping patches: node {int(i)} is also in {owner[int(i)]!r}")
            owner[int(i)] = name
    for name, ns in patches.items():
        c = ns.centroid(P)
        want = (hardware.engine(name.split(":", 1)[1]).gimbal if name.startswith("gimbal:")
                else next(a.structure_point for a in hardware.actuators if a.name == name.split(":", 1)[1]))
        if np.linalg.norm(c - want) > 1e-9:
            raise ValidationError(f"node_sets[{name}]", f"attach point off the structure: patch centroid {c} != hardware point {want}")

    # -- structure map S (3n x nq) ------------------------------------------------------------
    fixed = np.zeros(mesh.n_nodes, bool)
    fixed[clamp.nodes] = True          # clamped: Dirichlet; free: slaved to the interface's masters
    if boundary == "free":
        patches["clamp"] = clamp       # the interface fitting, last of the rigid patches
    if patch_model == "rigid":
        for ns in patches.values():
            fixed[ns.nodes] = True
    free_nodes = np.flatnonzero(~fixed)
    free_dofs = (3 * free_nodes[:, None] + np.arange(3)).ravel()
    n_free = free_dofs.size
    n_master = 6 * len(patches) if patch_model == "rigid" else 0
    n_beta = 2 * len(hardware.engines)
    nq = n_free + n_master + n_beta
    rows, cols, vals = [free_dofs], [np.arange(n_free)], [np.ones(n_free)]
    master_col = {}
    if patch_model == "rigid":
        for k, (name, ns) in enumerate(patches.items()):
            c0 = n_free + 6 * k
            master_col[name] = c0
            blocks = rigid_slave_blocks(ns, P)
            for i, blk in zip(ns.nodes, blocks):
                r, c = np.nonzero(np.abs(blk) > 0)
                rows.append(3 * i + r)
                cols.append(c0 + c)
                vals.append(blk[r, c])
    S = sp.csr_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))), shape=(n3, nq))

    def W(name: str) -> sp.csr_matrix:
        if patch_model == "rigid":
            c0 = master_col[name]
            return sp.csr_matrix((np.ones(6), (np.arange(6), c0 + np.arange(6))), shape=(6, nq))
        return (rbe3_rows(patches[name], P) @ S).tocsr()

    M = (S.T @ mesh.M @ S).tocsr()
    K = (S.T @ mesh.K @ S).tocsr()

    engines = []
    for k, e in enumerate(hardware.engines):
        mp = engine_mass_properties(e)
        Wg = W(f"gimbal:{e.name}")
        bidx = n_free + n_master + 2 * k + np.arange(2)
        Eb = sp.csr_matrix((np.ones(2), (np.arange(2), bidx)), shape=(2, nq))
        psi_tilde = (sp.csr_matrix(e.axes) @ Eb).tocsr()
        phi_0 = Wg[:3].tocsr()
        psi_0 = Wg[3:].tocsr()
        psi_beta = (psi_0 + psi_tilde).tocsr()
        Te = sp.vstack([phi_0, psi_beta]).tocsr()
        r = mp.cg
        Me = np.zeros((6, 6))
        Me[:3, :3] = mp.mass * np.eye(3)
        Me[:3, 3:] = -mp.mass * skew(r)
        Me[3:, :3] = mp.mass * skew(r)
        Me[3:, 3:] = mp.inertia_about(np.zeros(3))
        M = M + Te.T @ sp.csr_matrix(Me) @ Te
        engines.append(EngineRows(e.name, phi_0, psi_0, psi_beta, psi_tilde, bidx, mp, e.gimbal, e.axes,
                                  e.thrust, e.thrust_direction, e.K_n, e.D_n))
    M = (0.5 * (M + M.T)).tocsr()
    K = (0.5 * (K + K.T)).tocsr()

    interface_index = np.zeros(0, int)
    interface_point = None
    if boundary == "free":
        interface_index = master_col["clamp"] + np.arange(6)
        interface_point = clamp.centroid(P)
        pay = hardware.payload
        if pay is not None:            # rest of the vehicle: rigid 6x6 mass about the interface point
            Wi = W("clamp")
            Mp = np.zeros((6, 6))
            Mp[:3, :3] = pay.mass * np.eye(3)
            Mp[:3, 3:] = -pay.mass * skew(pay.cg)
            Mp[3:, :3] = pay.mass * skew(pay.cg)
            Mp[3:, 3:] = pay.inertia_about(np.zeros(3))
            M = (M + Wi.T @ sp.csr_matrix(Mp) @ Wi).tocsr()
            M = (0.5 * (M + M.T)).tocsr()

    B = np.zeros((nq, len(hardware.actuators)))
    by_name = {er.name: er for er in engines}
    for j, a in enumerate(hardware.actuators):
        er = by_name[a.engine]
        p = a.line_of_action
        arm = a.engine_point - er.gimbal
        u_b = er.phi_0 - sp.csr_matrix(skew(arm)) @ er.psi_beta
        u_a = W(f"attach:{a.name}")[:3]
        B[:, j] = (sp.csr_matrix(p[None, :]) @ (u_b - u_a)).toarray().ravel()
    prov = dict(mesh.provenance)
    prov.update({"patch_model": patch_model, "system_dofs": f"{nq}", "structure_free_dofs": f"{n_free}",
                 "hardware": hardware.name})
    if boundary == "free":
        prov["boundary"] = "free (interface node set 'clamp' a rigid fitting" + (
            f", payload {hardware.payload.mass:.6g} kg)" if hardware.payload is not None else ", no payload)")
    return FESystem(M=M, K=K, B=B, S=S, engines=tuple(engines), actuator_names=hardware.actuator_names,
                    actuator_engine=tuple(a.engine for a in hardware.actuators), patch_model=patch_model,
                    mesh=mesh, hardware=hardware, n_free=n_free, provenance=prov, boundary=boundary,
                    interface_index=interface_index, interface_point=interface_point)


def rigid_body_motion(system: FESystem, point=None) -> np.ndarray:
    """``R`` (nq, 6): the whole vehicle moving rigidly with the gimbals locked (``beta = 0``).

    Column k is the unit translation (k < 3) or the unit small rotation (k >= 3) about ``point``
    (default the global origin): every structure node ``u_i = t + theta x (x_i - point)``, every
    rigid patch master ``[t + theta x (c_P - point); theta]``, gimbal angles 0.  Then ``R^T M R``
    is the vehicle's rigid-body mass matrix ``[[m I, -m [c]x], [m [c]x, I_point]]`` (total mass m,
    centre of mass c from ``point``) and, for a free structure, ``K R = 0``."""
    x0 = np.zeros(3) if point is None else np.asarray(point, float)
    P = system.mesh.nodes
    nq = system.n_dofs
    R = np.zeros((nq, 6))
    # structure nodes: u = S q must equal the rigid field; S is a selection on the free nodes and
    # the rigid-slave map on the patches, so set the free-node rows and each master directly
    S = system.S.tocsc()
    field_ = np.zeros((3 * len(P), 6))
    d = P - x0
    for k in range(3):
        field_[k::3, k] = 1.0
    for k in range(3):
        e = np.zeros(3)
        e[k] = 1.0
        field_[:, 3 + k] = np.cross(e, d).ravel()
    n_free = system.n_free
    sel = S[:, :n_free]
    R[:n_free] = sel.T @ field_                       # free DoFs: their own rows (0/1 selection)
    n_beta = 2 * len(system.engines)
    n_master = nq - n_free - n_beta
    for c0 in range(n_free, n_free + n_master, 6):
        # the master is the motion [u_P; theta_P] of the patch point x_P; recover x_P from one slave
        # row block u_i = u_P - [x_i - x_P]x theta_P
        i = S[:, c0].nonzero()[0][0] // 3
        skew_d = -S[3 * i:3 * i + 3, c0 + 3:c0 + 6].toarray()
        x_P = P[i] - np.array([skew_d[2, 1], skew_d[0, 2], skew_d[1, 0]])
        R[c0:c0 + 3, :3] = np.eye(3)
        R[c0:c0 + 3, 3:] = -skew(x_P - x0)
        R[c0 + 3:c0 + 6, 3:] = np.eye(3)
    return R
