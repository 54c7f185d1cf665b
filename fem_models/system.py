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
    fixed[clamp.nodes] = True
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
    return FESystem(M=M, K=K, B=B, S=S, engines=tuple(engines), actuator_names=hardware.actuator_names,
                    actuator_engine=tuple(a.engine for a in hardware.actuators), patch_model=patch_model,
                    mesh=mesh, hardware=hardware, n_free=n_free, provenance=prov)
