"""Exudyn flexible-multibody model of the TVC system: the independent formulation MASV is checked against.

Model (SPEC Section 7)
----------------------
- Thrust structure: the FE mesh reduced by Hurty-Craig-Bampton (``ObjectFFRFreducedOrder``).  The
  reference node of the floating frame is fixed to ground (``ObjectJointGeneric``, all 6 axes).
  Static modes (recorded in ``model.metadata["static_modes"]``):

  * ``"RBE2"`` (default, rigid fittings): ``ComputeHurtyCraigBamptonModes(RBE2)`` with
    the clamp as the FIRST interface (excluded: its rigid motion is the floating frame, which is
    grounded, so every clamp node is fixed = Dirichlet clamp) and every gimbal / actuator patch as a
    further interface whose nodes follow a rigid-body motion about the patch's weighted centroid.
  * ``"RBE3"``: Exudyn's RBE3 mode with the clamp as first interface would only constrain the
    clamp's *weighted average* motion (the clamp nodes deform with zero average: a much softer
    boundary, and not the test stand).  This module therefore uses a documented construction: the
    clamp nodes are removed (Dirichlet rows of the mode basis are zero), and the RBE3 modes are
    computed on the remaining nodes with ``excludeRigidBodyMotion=False`` (6 static modes per
    gimbal / actuator patch: unit weighted-average motion with the others held in average, and
    fixed-interface eigenmodes constrained in the weighted average only).  The patches are then
    *not* rigid: they are seen only through the weighted-average markers below.

  Structural damping (SPEC 4.4, :mod:`fem_models.damping`): stiffness proportional,
  ``dampingMatrixReduced = beta K_r`` (``stiffness_damping = beta``): the FE structure's
  ``C = beta K_struct`` in the Craig-Bampton basis ``T`` (``T^T C T = beta K_r``), the damping
  MASV's system modes carry exactly.  ``dampingMatrixReduced`` is used, not the
  ``stiffnessProportionalDamping`` argument of ``AddObjectFFRFreducedOrder`` (the notes record a
  dropped stiffness-only term on the full-FFRF path; the explicit matrix leaves no doubt).  The
  design option ``zeta`` damps the eigenmodes of the reduced clamped structure instead
  (``M_r V diag(2 zeta omega) V^T M_r``): not the damping of MASV's system modes, no exact
  counterpart.  The actuators add none.

- Structure body (``structure_body``): ``"ffrf"`` is the ``ObjectFFRFreducedOrder`` above;
  ``"linear"`` (clamped RBE2 only) puts the same ``M_r``, ``K_r``, ``D_r`` and gravity
  load in a constant-matrix ``ObjectGenericODE2`` whose coordinates are the patch motions (a rigid
  node at each gimbal point, a point node at each actuator patch centroid, one generic node for the
  actuator patch rotations and the eigenmodes), :mod:`multibody.linear_body`: the same model up to
  the second-order difference of the patch rotation parameterisation stated there, 7-8x cheaper per
  step on the core stage.  ``"auto"`` picks it where it applies.  The markers below are then
  ``MarkerNodeRigid`` / ``MarkerNodePosition`` on those nodes.

- Gimbal spring and damper ``K_n``, ``D_n`` (SPEC 4.1): :func:`multibody.gimbal.add_gimbal_spring_damper`,
  a rotational spring-damper on the engine's rotation relative to the gimbal frame.

- Markers (Exudyn ``MarkerSuperElementRigid`` / ``MarkerSuperElementPosition`` documentation, checked
  against the 1.13.6 item interface).  With mesh nodes ``i`` of the patch, normalised weights
  ``w_i`` (``sum w_i = 1``, area weights from the FE side), reference positions ``x_i``, the
  weighted centroid ``x_avg = sum w_i x_i``, ``p_i = x_i - x_avg`` and displacements ``u_i``, in the
  body frame (which here is the grounded global frame, ``p_r = 0``, ``A_r = I``):

  * position (both markers): ``r_m = x_avg + o + sum w_i u_i``, ``o`` the marker ``offset`` (only
    the rigid marker has one; this model sets ``o = G - x_avg`` so the gimbal frame sits exactly at
    the hardware gimbal point ``G``);
  * rotation of the rigid marker (``useAlternativeApproach=True``, the default):
    ``theta_m = W^-1 sum w_i [p_i]x u_i``, ``W = -sum w_i [p_i]x [p_i]x = sum w_i (|p_i|^2 I - p_i p_i^T)``;
    with ``rotationsExponentialMap=2`` the marker rotation matrix is ``exp([theta_m]x)`` and the
    angular velocity uses the tangent map.  This is exactly the RBE3 map of SPEC 6.2.  For RBE2
    patches ``u_i = u + theta x p_i`` so the marker returns the fitting's motion exactly.
  * the position marker has no offset: the structure-side actuator point is the patch centroid
    (``metadata["attach_mismatch"]`` gives its distance to the hardware point; the FE side builds
    patches whose centroid is the hardware point).

- Engines: rigid bodies (``NodeType.RotationRxyz``, no Euler-parameter constraint), reference point at
  the centre of mass ``G + cg``, mass properties from ``fem_models.hardware.engine_mass_properties``,
  gravity ``hardware.gravity``, on ``CreateGenericJoint(constrainedAxes=[1,1,1,0,0,1])`` in a joint
  frame with axes ``[pitch_axis, yaw_axis, pitch x yaw]``: Tait-Bryan xyz relative rotation, so the
  two free angles are pitch then yaw (Cardan), roll locked.  Follower thrust ``F_T u0`` as a
  body-fixed force at the gimbal point (on the engine axis, no moment about the gimbal).

- Actuators: ``ObjectConnectorSpringDamper`` between the structure patch marker and a
  ``MarkerBodyPosition`` at the engine point ``b``; ``referenceLength`` = the null length, so
  ``deltaL = x_a`` (geometric stroke).  Force user function returns ``K_ac (x_a - x_i)`` (Exudyn's
  force is positive in tension; SPEC ``f = K_ac (x_i - x_a)`` pushes apart).  Four ODE1 states
  ``[x_i, z_d, Q, z_v]`` per actuator (``NodeGenericODE1`` + ``ObjectGenericODE1``) with the
  right-hand side of :mod:`multibody.hydraulics`.  Commands ``i_c(t)`` are read from
  ``model.commands[name]`` (a callable of time in s returning A), which :func:`multibody.simulate`
  replaces.

Speed: set ``sys.exudynFast = True`` before the first ``import exudyn`` (fast module without range
checks, ~1.7x faster) for production runs; tests run the checked module.
"""
from __future__ import annotations

import contextlib
import os
from dataclasses import dataclass, field
from typing import Callable

import numpy as np
import scipy.sparse as sps
import scipy.sparse.linalg as spla

import exudyn as exu
import exudyn.itemInterface as eii
from exudyn.FEM import FEMinterface, HCBstaticModeSelection, ObjectFFRFreducedOrderInterface
from exudyn.rigidBodyUtilities import RigidBodyInertia

from fem_models.hardware import Hardware, engine_mass_properties
from fem_models.mesh import load_mesh
from fem_models.modes import arpack_start
from masv.validation import ValidationError

from . import linear_body, nonlinear
from .gimbal import add_gimbal_spring_damper
from .hydraulics import actuator_force, actuator_rhs, zero_command

STATIC_MODES = ("RBE2", "RBE3")
STRUCTURE_BODIES = linear_body.STRUCTURE_BODIES + ("auto",)


def linear_body_applies(hardware: Hardware, static_modes: str) -> bool:
    """Whether the linear structure body can stand for the FFRF one: a clamped (grounded) frame and
    rigid (RBE2) patches (:mod:`multibody.linear_body`)."""
    return hardware.boundary == "clamped" and static_modes == "RBE2"


@dataclass
class EngineItems:
    """Exudyn items of one engine (indices into ``model.mbs``)."""

    name: str
    body: object            # ObjectIndex of the rigid body
    node: object            # NodeIndex of its rigid-body node
    gimbal_marker: object   # MarkerSuperElementRigid on the gimbal patch
    joint: object           # ObjectJointGeneric (Cardan)
    thrust_load: object | None
    mass: float
    cg: np.ndarray          # COM relative to the gimbal, global axes
    inertia_cg: np.ndarray
    axes: np.ndarray        # (3, 2) pitch, yaw
    gimbal: np.ndarray
    sensor_rotation: object = None  # joint relative rotation (Tait-Bryan in the joint frame)
    host: object = None             # body on the Cardan joint carrying the actuators (engine, or gimbal block)
    host_origin: np.ndarray | None = None   # its reference point (None: the engine's, G + cg)
    friction: object = None         # gimbal friction connector (multibody.nonlinear), if any


@dataclass
class ActuatorItems:
    """Exudyn items of one actuator."""

    name: str
    engine: str
    params: object
    structure_marker: object
    engine_marker: object
    connector: object       # ObjectConnectorSpringDamper
    ode1_node: object
    ode1_object: object
    reference_length: float
    sensor_distance: object
    sensor_states: object
    structure_point: np.ndarray   # marker point (patch centroid)
    engine_point: np.ndarray


@dataclass
class ExudynTVCModel:
    """A built (assembled) Exudyn TVC model; see the module docstring for its kinematics."""

    SC: object
    mbs: object
    hardware: Hardware
    fem: FEMinterface
    ffrf: object                  # ObjectIndex of the structure body: ObjectFFRFreducedOrder, or the linear ObjectGenericODE2
    # (metadata["structure_body"]); the linear body has no rigid node (None) and its modal node holds
    # the actuator patch rotations and the eigenmode coordinates (multibody.linear_body)
    ffrf_rigid_node: object
    ffrf_modal_node: object
    engines: dict
    actuators: dict
    commands: dict
    metadata: dict = field(default_factory=dict)
    reduced_mass: np.ndarray | None = None
    reduced_stiffness: np.ndarray | None = None

    @property
    def actuator_names(self) -> tuple:
        return tuple(self.actuators)

    @property
    def engine_names(self) -> tuple:
        return tuple(self.engines)


# -- FE side ---------------------------------------------------------------------------------

def _node_set(fem: FEMinterface, name: str) -> tuple[np.ndarray, np.ndarray]:
    for ns in fem.nodeSets:
        if ns.get("Name") == name:
            nodes = np.asarray(ns["NodeNumbers"], dtype=int)
            w = np.asarray(ns.get("NodeWeights", np.full(len(nodes), 1.0 / len(nodes))), float)
            if len(nodes) < 3 or len(w) != len(nodes) or np.any(w < 0) or w.sum() <= 0:
                raise ValidationError(f"fem.nodeSets[{name}]", "expected >= 3 nodes with non-negative weights")
            return nodes, w / w.sum()
    raise ValidationError("fem.nodeSets", f"missing node set {name!r}; have {[ns.get('Name') for ns in fem.nodeSets]}")


def _as_fem(mesh) -> FEMinterface:
    if isinstance(mesh, FEMinterface):
        return mesh
    try:
        from fem_models.mesh import to_exudyn_fem
    except ImportError as exc:  # pragma: no cover - depends on the fem helper's module
        raise ValidationError("mesh", "expected an exudyn FEMinterface or a fem_models.mesh.StructureMesh") from exc
    return to_exudyn_fem(mesh)


def _interleaved(nodes: np.ndarray) -> np.ndarray:
    return (3 * nodes[:, None] + np.arange(3)[None, :]).ravel()


@contextlib.contextmanager
def _seeded_arpack():
    """Make Exudyn's ``eigsh`` calls deterministic while inside.

    ``FEMinterface.ComputeHurtyCraigBamptonModes`` calls ``scipy.sparse.linalg.eigsh`` (imported
    inside the function) without a start vector, so ARPACK starts from a random vector drawn from
    OS entropy and the Craig-Bampton modes differ run to run at the 1e-10 level.  Seeding numpy's
    global RNG would not help (scipy draws from a fresh ``default_rng()``), so for the duration of
    the call ``scipy.sparse.linalg.eigsh`` is replaced by a wrapper that passes the seeded start
    vector of :func:`fem_models.modes.arpack_start` when none is given; the original is restored
    on exit (also on error).
    """
    original = spla.eigsh

    def eigsh(A, k=6, M=None, sigma=None, which="LM", v0=None, *args, **kwargs):
        if v0 is None:
            v0 = arpack_start(A.shape[0], np.result_type(A.dtype, float))
        return original(A, k, M, sigma, which, v0, *args, **kwargs)

    spla.eigsh = eigsh
    try:
        yield
    finally:
        spla.eigsh = original


def skew_matrix(v) -> np.ndarray:
    """``exudyn.rigidBodyUtilities.ComputeSkewMatrix`` without its Python loop over nodes and columns.

    A vector of ``3 n`` components gives the (3 n, 3) stack of the nodes' ``[v_i]x``; a (3 n, m)
    matrix gives (3 n, 3 m), column ``j`` of ``v`` in block column ``j``.  The same entries, signs
    of zero included (the unset ones are +0.0, the negated ones ``-v``), so the arrays are
    bit-identical to Exudyn's (tested); on the core stage (5,628 nodes x 112 modes) Exudyn's loops
    took 2.5 s CPU of the model build."""
    v = np.asarray(v, float)
    cols = v.reshape(-1, 1) if v.ndim == 1 else v
    n, m = cols.shape[0] // 3, cols.shape[1]
    x, y, z = (cols[k:3 * n:3] for k in range(3))             # (n, m) each
    sm = np.zeros((n, 3, m, 3))                                # node, row, column of v, column of [v]x
    sm[:, 0, :, 1], sm[:, 0, :, 2] = -z, y
    sm[:, 1, :, 0], sm[:, 1, :, 2] = z, -x
    sm[:, 2, :, 0], sm[:, 2, :, 1] = -y, x
    return sm.reshape(3 * n, 3 * m)


@contextlib.contextmanager
def _fast_skew():
    """``exudyn.FEM.ComputeSkewMatrix`` is :func:`skew_matrix` while inside (restored on exit)."""
    import exudyn.FEM as exu_fem

    original = exu_fem.ComputeSkewMatrix
    exu_fem.ComputeSkewMatrix = skew_matrix
    try:
        yield
    finally:
        exu_fem.ComputeSkewMatrix = original


def compute_static_modes(fem: FEMinterface, clamp, interfaces, weights, n_modes: int, static_modes: str) -> None:
    """Set ``fem.modeBasis`` / ``fem.eigenValues`` to the Craig-Bampton basis (module docstring).

    ``clamp`` is a node array; ``interfaces``/``weights`` lists for the gimbal and actuator patches.
    The eigensolves start from a seeded vector (:func:`_seeded_arpack`): bit-identical run to run.
    """
    with _seeded_arpack():
        _compute_static_modes(fem, clamp, interfaces, weights, n_modes, static_modes)


#: Craig-Bampton bases already computed in this process, by content (:func:`cached_static_modes`).
_CB_CACHE: dict = {}
#: Bases kept (each is 3 x nodes x modes doubles: 12 MB for the default core stage).
CB_CACHE_SIZE = 4


def _cb_key(fem: FEMinterface, clamp, interfaces, weights, n_modes: int, static_modes: str) -> str:
    """SHA-256 of everything the Craig-Bampton basis depends on: node positions, M and K (values
    and pattern), the clamp, the patches with their weights, the number of modes and the kind."""
    import hashlib

    h = hashlib.sha256(f"{int(n_modes)}|{static_modes}".encode())
    parts = [fem.GetNodePositionsAsArray(), np.asarray(clamp)]
    for mat in (fem.GetStiffnessMatrix(sparse=True), fem.GetMassMatrix(sparse=True)):
        c = sps.csr_matrix(mat)
        c.sort_indices()
        parts += [c.indptr, c.indices, c.data]
    parts += [np.asarray(i) for i in interfaces] + [np.asarray(w, float) for w in weights]
    for a in parts:
        a = np.ascontiguousarray(a)
        h.update(f"{a.dtype}{a.shape}".encode())
        h.update(a.tobytes())
    return h.hexdigest()


def cached_static_modes(fem: FEMinterface, clamp, interfaces, weights, n_modes: int, static_modes: str) -> None:
    """:func:`compute_static_modes`, computed once per content in this process.

    The basis depends on the mesh, the patches and the mode count only, never on the loads: the
    unloaded and nonlinear variants of a case (``verification.formulations.unloaded``, V12) rebuild
    the Exudyn model on the same mesh and reuse it (a copy: bit-identical to computing it again,
    the solve being seeded)."""
    key = _cb_key(fem, clamp, interfaces, weights, n_modes, static_modes)
    hit = _CB_CACHE.get(key)
    if hit is None:
        compute_static_modes(fem, clamp, interfaces, weights, n_modes, static_modes)
        hit = (np.array(fem.modeBasis["matrix"]), np.array(fem.eigenValues), fem.modeBasis.get("type", "HCBmodes"))
        while len(_CB_CACHE) >= CB_CACHE_SIZE:
            _CB_CACHE.pop(next(iter(_CB_CACHE)))
        _CB_CACHE[key] = hit
    fem.modeBasis = {"matrix": hit[0].copy(), "type": hit[2]}
    fem.eigenValues = hit[1].copy()


def _compute_static_modes(fem, clamp, interfaces, weights, n_modes: int, static_modes: str) -> None:
    clamp_w = np.full(len(clamp), 1.0 / len(clamp))
    if static_modes == "RBE2":
        fem.ComputeHurtyCraigBamptonModes(boundaryNodesList=[clamp] + list(interfaces), nEigenModes=n_modes,
                                          useSparseSolver=True, computationMode=HCBstaticModeSelection.RBE2,
                                          boundaryNodesWeights=[clamp_w] + list(weights), excludeRigidBodyMotion=True)
        return
    if static_modes != "RBE3":
        raise ValidationError("static_modes", f"expected one of {STATIC_MODES}, got {static_modes!r}")
    # Dirichlet clamp construction: reduce the FE problem to the unclamped nodes.
    P = fem.GetNodePositionsAsArray()
    nn = len(P)
    free = np.setdiff1d(np.arange(nn), clamp)
    remap = -np.ones(nn, dtype=int)
    remap[free] = np.arange(len(free))
    dofs = _interleaved(free)
    K = sps.csr_matrix(fem.GetStiffnessMatrix(sparse=True))[dofs][:, dofs]
    M = sps.csr_matrix(fem.GetMassMatrix(sparse=True))[dofs][:, dofs]
    sub = FEMinterface()
    sub.nodes = {"Position": P[free]}
    sub.stiffnessMatrix = K.tocsr()
    sub.massMatrix = M.tocsr()
    sub_if = [remap[np.asarray(i)] for i in interfaces]
    if any(np.any(i < 0) for i in sub_if):
        raise ValidationError("fem.nodeSets", "an interface patch overlaps the clamp")
    sub.ComputeHurtyCraigBamptonModes(boundaryNodesList=sub_if, nEigenModes=n_modes, useSparseSolver=True,
                                      computationMode=HCBstaticModeSelection.RBE3,
                                      boundaryNodesWeights=list(weights), excludeRigidBodyMotion=False)
    B = np.zeros((3 * nn, sub.modeBasis["matrix"].shape[1]))
    B[dofs] = sub.modeBasis["matrix"]
    fem.modeBasis = {"matrix": B, "type": "HCBmodes"}
    fem.eigenValues = sub.eigenValues


# -- marker node subsets (speed) ---------------------------------------------------------------

#: Nodes kept in a patch marker when the patch is rigid (RBE2).  A marker evaluates every one of its
#: mesh nodes from the mode basis at each residual (O(nodes x modes)): on core-stage-ambient the
#: patch markers were most of the flexible body's cost per step.
MARKER_NODES_RBE2 = 8
#: A patch counts as rigid when its mode-basis rows are affine in the node positions to this
#: relative accuracy (least-squares fit, every mode).
RIGID_PATCH_RTOL = 1e-9


def marker_nodes(nodes: np.ndarray, w: np.ndarray, P: np.ndarray, basis: np.ndarray, static_modes: str):
    """``(nodes, weights)`` of a patch marker: all the patch's nodes, or for an RBE2 patch a
    spread subset with the same weighted centroid.

    In the RBE2 Craig-Bampton basis a patch moves rigidly: every mode displaces its nodes by an
    affine field ``u_i = t + Theta x_i`` (checked here to :data:`RIGID_PATCH_RTOL`, else the patch is
    kept whole).  The weighted average of an affine field is its value at the weighted centroid, so
    any node subset with positive weights, the same centroid and not collinear gives the same
    position, and the same rotation (the least-squares rotation of a rigid field is exact), to
    round-off.  Subset: :data:`MARKER_NODES_RBE2` nodes by farthest-point sampling, weights
    nearest to uniform with ``sum w = 1`` and ``sum w x = centroid``; kept only if all positive.
    """
    nodes = np.asarray(nodes)
    if static_modes != "RBE2" or len(nodes) <= MARKER_NODES_RBE2:
        return nodes, w
    X = P[nodes] - w @ P[nodes]
    Phi = basis[_interleaved(nodes)].reshape(len(nodes), 3, -1)           # (nodes, xyz, modes)
    A1 = np.hstack([np.ones((len(nodes), 1)), X])
    coef, *_ = np.linalg.lstsq(A1, Phi.reshape(len(nodes), -1), rcond=None)
    fit = np.abs(A1 @ coef - Phi.reshape(len(nodes), -1)).max()
    if not fit <= RIGID_PATCH_RTOL * max(np.abs(Phi).max(), 1e-300):
        return nodes, w                                                    # not rigid: keep every node
    pick = [int(np.argmax(np.einsum("ij,ij->i", X, X)))]
    d = np.linalg.norm(X - X[pick[0]], axis=1)
    while len(pick) < MARKER_NODES_RBE2:
        k = int(np.argmax(d))
        pick.append(k)
        d = np.minimum(d, np.linalg.norm(X - X[k], axis=1))
    Xs = X[pick]
    A = np.vstack([np.ones(len(pick)), Xs.T])                              # sum w = 1, sum w x = 0
    u = np.full(len(pick), 1.0 / len(pick))
    ws = u + A.T @ np.linalg.lstsq(A @ A.T, np.array([1.0, 0.0, 0.0, 0.0]) - A @ u, rcond=None)[0]
    if np.any(ws <= 0) or np.abs(ws @ Xs).max() > 1e-12 * np.abs(X).max() or np.linalg.matrix_rank(Xs, 1e-6 * np.abs(X).max()) < 2:
        return nodes, w
    return nodes[pick], ws


# -- model -----------------------------------------------------------------------------------

def build_exudyn_model(mesh, hardware: Hardware, n_modes: int, static_modes: str = "RBE2", commands=None,
                       progress: Callable[[str], None] | None = None, zeta: float | None = None,
                       stiffness_damping: float = 0.0, structure_body: str = "ffrf") -> ExudynTVCModel:
    """Build and assemble the Exudyn TVC model (module docstring).

    Parameters
    ----------
    mesh : fem_models.mesh.StructureMesh, path of a saved one (``masv-femesh`` .npz), or exudyn.FEM.FEMinterface
        Structure FE data with node sets ``"clamp"``, ``"gimbal:<engine>"``, ``"attach:<actuator>"``
        (area weights in ``NodeWeights``).  A FEMinterface is modified (its mode basis is set).
    hardware : Hardware
    n_modes : int
        Number of fixed-interface eigenmodes (the basis has ``6 * patches + n_modes`` modes).
    static_modes : {"RBE2", "RBE3"}
    commands : dict actuator -> callable(t) -> A, optional
        Command currents ``i_c``; default zero.
    zeta : float or None
        Design option: modal damping ratio of the reduced clamped structure's eigenmodes (not
        MASV's damping; module docstring).  None: 0.005 without ``stiffness_damping`` (the
        previous default), else 0.
    stiffness_damping : float
        ``beta`` (s) of the structural damping ``C = beta K_struct`` (SPEC 4.4): ``C_r = beta K_r``.
    structure_body : {"ffrf", "linear", "auto"}
        ``"ffrf"``: ``ObjectFFRFreducedOrder`` (any boundary, RBE2 or RBE3).  ``"linear"`` (clamped
        RBE2 structures only, else a ValidationError): the same Craig-Bampton matrices as a
        constant-matrix ``ObjectGenericODE2`` whose coordinates are the patch motions
        (:mod:`multibody.linear_body`), the same model at a fraction of the cost per residual.
        ``"auto"``: ``"linear"`` where it applies (:func:`linear_body_applies`), else ``"ffrf"``.
    """
    say = progress or (lambda s: None)
    if isinstance(mesh, (str, os.PathLike)):
        mesh = load_mesh(mesh)            # validated on loading; errors name the file and the field
    if not isinstance(hardware, Hardware):
        raise ValidationError("hardware", "expected fem_models.hardware.Hardware")
    if not isinstance(n_modes, (int, np.integer)) or n_modes < 0:
        raise ValidationError("n_modes", f"expected a non-negative integer, got {n_modes!r}")
    if static_modes not in STATIC_MODES:
        raise ValidationError("static_modes", f"expected one of {STATIC_MODES}, got {static_modes!r}")
    if structure_body not in STRUCTURE_BODIES:
        raise ValidationError("structure_body", f"expected one of {STRUCTURE_BODIES}, got {structure_body!r}")
    if structure_body == "auto":
        structure_body = "linear" if linear_body_applies(hardware, static_modes) else "ffrf"
    if structure_body == "linear" and not linear_body_applies(hardware, static_modes):
        raise ValidationError("structure_body", "the linear structure body needs a clamped structure with RBE2 "
                              f"patches (its frame grounded, its patches rigid); got boundary {hardware.boundary!r}, "
                              f"static_modes {static_modes!r}: use 'ffrf'")
    commands = dict(commands or {})
    unknown = sorted(set(commands) - set(hardware.actuator_names))
    if unknown:
        raise ValidationError("commands", f"unknown actuators {unknown}; actuators: {list(hardware.actuator_names)}")
    for a in hardware.actuator_names:
        commands.setdefault(a, zero_command)

    fem = _as_fem(mesh)
    P = fem.GetNodePositionsAsArray()
    clamp, clamp_w = _node_set(fem, "clamp")
    if hardware.boundary == "free" and static_modes != "RBE2":
        raise ValidationError("static_modes", "a free (flight) structure floats on its RBE2 interface: "
                              f"expected static_modes 'RBE2', got {static_modes!r}")
    patch_names = [f"gimbal:{e.name}" for e in hardware.engines] + [f"attach:{a.name}" for a in hardware.actuators]
    patches = {n: _node_set(fem, n) for n in patch_names}
    say(f"Craig-Bampton modes ({static_modes}, {len(patches)} patches, {n_modes} eigenmodes)")
    cached_static_modes(fem, clamp, [patches[n][0] for n in patch_names], [patches[n][1] for n in patch_names],
                        int(n_modes), static_modes)

    SC = exu.SystemContainer()
    mbs = SC.AddSystem()
    g = np.asarray(hardware.gravity, float)
    say("reduced matrices")
    linear = structure_body == "linear"
    if linear:
        Mr, Kr = linear_body.reduced_matrices(fem, np.asarray(fem.modeBasis["matrix"]))
    else:
        with _fast_skew():
            cms = ObjectFFRFreducedOrderInterface(fem, rigidBodyNodeType=exu.NodeType.RotationRxyz)
        objs = cms.AddObjectFFRFreducedOrder(mbs, positionRef=[0, 0, 0], initialVelocity=[0, 0, 0],
                                             initialAngularVelocity=[0, 0, 0], gravity=list(g))
        oF, nR, nG = objs["oFFRFreducedOrder"], objs["nRigidBody"], objs["nGenericODE2"]
        Mr = np.asarray(cms.massMatrixReduced)
        Kr = np.asarray(cms.stiffnessMatrixReduced)
    if zeta is None:
        zeta = 0.005 if not stiffness_damping else 0.0
    if not (np.isfinite(stiffness_damping) and stiffness_damping >= 0 and np.isfinite(zeta) and 0 <= zeta < 1):
        raise ValidationError("damping", f"expected beta >= 0 s and 0 <= zeta < 1, got {stiffness_damping!r}, {zeta!r}")
    if stiffness_damping > 0 and zeta > 0:
        raise ValidationError("damping", "give either the structural beta or the modal zeta, not both")
    Dr = None
    if stiffness_damping > 0:
        Dr = stiffness_damping * 0.5 * (Kr + Kr.T)
    elif zeta > 0:
        import scipy.linalg as sla
        w2, V = sla.eigh(Kr, Mr)
        om = np.sqrt(np.maximum(w2, 0.0))
        Dr = Mr @ V @ np.diag(2 * zeta * om) @ V.T @ Mr
        Dr = 0.5 * (Dr + Dr.T)
    marker_patches = {n: marker_nodes(*patches[n], P, fem.modeBasis["matrix"], static_modes) for n in patch_names}
    lin = None
    payload_body = None
    if linear:
        lin = linear_body.add_linear_body(mbs, fem, P, [(e.name, e.gimbal) for e in hardware.engines],
                                          list(hardware.actuator_names), marker_patches, Mr, Kr, Dr, g)
        oF, nR, nG = lin.obj, None, lin.generic_node
    else:
        if Dr is not None:
            mc = exu.MatrixContainer()
            mc.SetWithDenseMatrix(Dr, useDenseMatrix=False)
            mbs.SetObjectParameter(oF, "dampingMatrixReduced", mc)
        mRef = mbs.AddMarker(eii.MarkerNodeRigid(nodeNumber=nR))
        if hardware.boundary == "free":
            payload_body = _float_free(mbs, hardware, mRef, clamp_w @ P[clamp], g)
        else:
            oGround = mbs.AddObject(eii.ObjectGround())
            mG = mbs.AddMarker(eii.MarkerBodyRigid(bodyNumber=oGround, localPosition=[0, 0, 0]))
            mbs.AddObject(eii.ObjectJointGeneric(markerNumbers=[mG, mRef], constrainedAxes=[1] * 6,
                                                 visualization=eii.VObjectJointGeneric(show=False)))

    engines, actuators, mismatch = {}, {}, {}
    for e in hardware.engines:
        nodes, w = patches[f"gimbal:{e.name}"]
        centroid = w @ P[nodes]
        m_nodes, m_w = marker_patches[f"gimbal:{e.name}"]
        if linear:       # node at G: displacement = the patch centroid's, angles = the patch rotation
            mGim = mbs.AddMarker(eii.MarkerNodeRigid(nodeNumber=lin.engine_nodes[e.name]))
        else:
            mGim = mbs.AddMarker(eii.MarkerSuperElementRigid(bodyNumber=oF, meshNodeNumbers=list(map(int, m_nodes)),
                                                             weightingFactors=list(m_w), offset=list(e.gimbal - centroid),
                                                             useAlternativeApproach=True, rotationsExponentialMap=2,
                                                             visualization=eii.VMarkerSuperElementRigid(show=False)))
        mp = engine_mass_properties(e)
        body = mbs.CreateRigidBody(inertia=RigidBodyInertia(mass=mp.mass, inertiaTensor=mp.inertia_cg),
                                   referencePosition=list(e.gimbal + mp.cg), gravity=list(g),
                                   nodeType=exu.NodeType.RotationRxyz, create2D=False)
        node = mbs.GetObject(body)["nodeNumber"]
        a1, a2 = e.pitch_axis, e.yaw_axis
        R = np.column_stack([a1, a2, np.cross(a1, a2)])
        host, host_origin = nonlinear.gimbal_host(mbs, hardware.nonlinear, body, e.gimbal + mp.cg, e.gimbal, R, g,
                                                   beta=stiffness_damping)
        joint = mbs.CreateGenericJoint(itemNumbers=[mGim, host], rotationMatrixAxes=R,
                                       constrainedAxes=[1, 1, 1, 0, 0, 1], useGlobalFrame=True, show=False)
        add_gimbal_spring_damper(mbs, mGim, body, -mp.cg, e.K_n, e.D_n)
        load = None
        if e.thrust > 0:
            load = mbs.CreateForce(itemNumber=body, localPosition=list(-mp.cg),
                                   loadVector=list(e.thrust * e.thrust_direction), bodyFixed=True)
        sRot = mbs.AddSensor(eii.SensorObject(objectNumber=joint, outputVariableType=exu.OutputVariableType.Rotation,
                                              storeInternal=True, writeToFile=False))
        friction = nonlinear.add_gimbal_friction(mbs, hardware.nonlinear, mGim, host,
                                                 e.gimbal + mp.cg if host_origin is None else host_origin, e.gimbal, R)
        engines[e.name] = EngineItems(e.name, body, node, mGim, joint, load, mp.mass, mp.cg, mp.inertia_cg,
                                      e.axes, e.gimbal, sRot, host, host_origin, friction)

    for a in hardware.actuators:
        eng = engines[a.engine]
        nodes, w = patches[f"attach:{a.name}"]
        centroid = w @ P[nodes]
        mismatch[a.name] = float(np.linalg.norm(centroid - a.structure_point))
        m_nodes, m_w = marker_patches[f"attach:{a.name}"]
        if linear:
            mS = mbs.AddMarker(eii.MarkerNodePosition(nodeNumber=lin.actuator_nodes[a.name]))
        else:
            mS = mbs.AddMarker(eii.MarkerSuperElementPosition(bodyNumber=oF, meshNodeNumbers=list(map(int, m_nodes)),
                                                              weightingFactors=list(m_w),
                                                              visualization=eii.VMarkerSuperElementPosition(show=False)))
        origin = eng.gimbal + eng.cg if eng.host_origin is None else eng.host_origin
        mE = mbs.AddMarker(eii.MarkerBodyPosition(bodyNumber=eng.host, localPosition=list(a.engine_point - origin)))
        L0 = float(np.linalg.norm(a.engine_point - centroid))
        nOde = mbs.AddNode(eii.NodeGenericODE1(referenceCoordinates=[0.0] * 4, initialCoordinates=[0.0] * 4,
                                               numberOfODE1Coordinates=4))

        def spring_force(mbs_, t, itemNumber, deltaL, deltaL_t, stiffness, damping, force,
                         _n=nOde, _p=a.params):
            x_i = mbs_.GetNodeOutput(_n, exu.OutputVariableType.Coordinates)[0]
            return -actuator_force(_p, x_i, deltaL)     # Exudyn's spring force is positive in tension

        if nonlinear.has_load_path(hardware.nonlinear):   # deadband / load spring (multibody.nonlinear)
            def spring_force(mbs_, t, itemNumber, deltaL, deltaL_t, stiffness, damping, force,
                             _n=nOde, _p=a.params, _nl=hardware.nonlinear):
                x_i = mbs_.GetNodeOutput(_n, exu.OutputVariableType.Coordinates)[0]
                return -nonlinear.load_path_force(_p.K_ac, x_i - deltaL, _nl)

        oSD = mbs.AddObject(eii.ObjectConnectorSpringDamper(markerNumbers=[mS, mE], referenceLength=L0,
                                                            stiffness=a.params.K_ac, damping=0.0,
                                                            springForceUserFunction=spring_force,
                                                            visualization=eii.VObjectConnectorSpringDamper(show=False)))

        def rhs(mbs_, t, itemNumber, q, _oSD=oSD, _L0=L0, _p=a.params, _name=a.name, _cmd=commands):
            x_a = mbs_.GetObjectOutput(_oSD, exu.OutputVariableType.Distance) - _L0
            return actuator_rhs(_p, q, x_a, _cmd[_name](t))

        if nonlinear.has_load_path(hardware.nonlinear):
            def rhs(mbs_, t, itemNumber, q, _oSD=oSD, _L0=L0, _p=a.params, _name=a.name, _cmd=commands,
                    _nl=hardware.nonlinear):
                x_a = mbs_.GetObjectOutput(_oSD, exu.OutputVariableType.Distance) - _L0
                return actuator_rhs(_p, q, x_a, _cmd[_name](t), force=nonlinear.load_path_force(_p.K_ac, q[0] - x_a, _nl))

        oOde = mbs.AddObject(eii.ObjectGenericODE1(nodeNumbers=[nOde], rhsUserFunction=rhs))
        sD = mbs.AddSensor(eii.SensorObject(objectNumber=oSD, outputVariableType=exu.OutputVariableType.Distance,
                                            storeInternal=True, writeToFile=False))
        sY = mbs.AddSensor(eii.SensorNode(nodeNumber=nOde, outputVariableType=exu.OutputVariableType.Coordinates,
                                          storeInternal=True, writeToFile=False))
        actuators[a.name] = ActuatorItems(a.name, a.engine, a.params, mS, mE, oSD, nOde, oOde, L0, sD, sY, centroid,
                                          np.asarray(a.engine_point, float))
    say("assemble")
    mbs.Assemble()
    nb = fem.modeBasis["matrix"].shape[1]
    metadata = {
        "static_modes": static_modes,
        "structure_body": structure_body,
        "clamp": ("none: free-free, the clamp node set is the rigid (RBE2) vehicle interface, first interface, "
                  "floating" + (", carrying the payload body" if payload_body is not None else "")
                  if hardware.boundary == "free" else
                  "Dirichlet on all clamp nodes" + (" (RBE2 first interface, grounded)" if static_modes == "RBE2"
                                                    else " (clamp nodes removed before RBE3 modes)")),
        "boundary": hardware.boundary,
        "n_rigid": 2 * len(hardware.engines) + (6 if hardware.boundary == "free" else 0),
        "payload_body": payload_body,
        "patch_kinematics": "rigid (RBE2)" if static_modes == "RBE2" else "weighted average (RBE3)",
        "n_eigenmodes": int(n_modes),
        "n_cb_modes": int(np.asarray(fem.eigenValues).size),   # fixed-interface modes built (what the basis holds)
        "n_static_modes": int(nb - np.asarray(fem.eigenValues).size),
        "n_modes_total": int(nb),
        "n_fe_nodes": int(len(P)),
        "fixed_interface_frequencies_hz": (np.sqrt(np.abs(np.asarray(fem.eigenValues))) / (2 * np.pi)).tolist(),
        "zeta": float(zeta),
        "stiffness_damping_beta_s": float(stiffness_damping),
        "attach_mismatch": mismatch,
        "exudyn_version": exu.__version__,
        "exudyn_fast": bool(getattr(__import__("sys"), "exudynFast", False)),
    }
    if lin is not None:
        metadata["linear_body_coordinates"] = lin.coordinate_check
    return ExudynTVCModel(SC, mbs, hardware, fem, oF, nR, nG, engines, actuators, commands, metadata, Mr, Kr)


def linear_twin(model: ExudynTVCModel) -> ExudynTVCModel:
    """The same model with the linear structure body, or ``model`` itself when it has it already or
    when the linear body does not apply (free structure, RBE3 patches).

    Rebuilt from the model's own FE data, hardware, mode count, damping and commands (the
    Craig-Bampton basis comes from :func:`cached_static_modes`: no second solve in a process that
    built the FFRF model)."""
    md = model.metadata
    if md.get("structure_body") == "linear" or not linear_body_applies(model.hardware, md["static_modes"]):
        return model
    return build_exudyn_model(model.fem, model.hardware, n_modes=md["n_eigenmodes"], static_modes=md["static_modes"],
                              commands=dict(model.commands), zeta=md["zeta"], stiffness_damping=md["stiffness_damping_beta_s"],
                              structure_body="linear")


def _float_free(mbs, hardware: Hardware, mRef, interface_point: np.ndarray, g: np.ndarray):
    """Free-free (flight): the floating frame's reference node stays free; the payload (the rest
    of the vehicle) is a rigid body fixed to it (``ObjectJointGeneric``, all 6 axes).

    In the RBE2 Craig-Bampton basis the first interface (the clamp node set) has zero rows, so it
    moves rigidly with the floating frame: it is the rigid interface fitting of the FE side
    (:mod:`fem_models.system`).  The frame's reference point is the global origin; the payload's
    centre of mass is at the interface's area-weighted centroid (the FE side's interface point)
    plus ``payload.cg``.  Returns the payload body (ObjectIndex) or None."""
    pay = hardware.payload
    if pay is None:
        return None
    x_c = np.asarray(interface_point, float) + pay.cg
    body = mbs.CreateRigidBody(inertia=RigidBodyInertia(mass=pay.mass, inertiaTensor=pay.inertia_cg),
                               referencePosition=list(x_c), gravity=list(g),
                               nodeType=exu.NodeType.RotationRxyz, create2D=False)
    mP = mbs.AddMarker(eii.MarkerBodyRigid(bodyNumber=body, localPosition=list(-x_c)))
    mbs.AddObject(eii.ObjectJointGeneric(markerNumbers=[mRef, mP], constrainedAxes=[1] * 6,
                                         visualization=eii.VObjectJointGeneric(show=False)))
    return body


def marker_points(model: ExudynTVCModel) -> dict:
    """Reference-configuration points from the Exudyn markers (V5): per actuator ``a``, ``b``, ``p`` and
    per engine the gimbal frame origin ``G`` and its axes (columns pitch, yaw)."""
    mbs = model.mbs
    cfg = exu.ConfigurationType.Reference
    out = {"actuators": {}, "engines": {}}
    for name, it in model.actuators.items():
        a = np.asarray(mbs.GetMarkerOutput(it.structure_marker, exu.OutputVariableType.Position, configuration=cfg))
        b = np.asarray(mbs.GetMarkerOutput(it.engine_marker, exu.OutputVariableType.Position, configuration=cfg))
        out["actuators"][name] = {"a": a, "b": b, "p": (b - a) / np.linalg.norm(b - a)}
    for name, it in model.engines.items():
        G = np.asarray(mbs.GetMarkerOutput(it.gimbal_marker, exu.OutputVariableType.Position, configuration=cfg))
        A = np.asarray(mbs.GetMarkerOutput(it.gimbal_marker, exu.OutputVariableType.RotationMatrix,
                                           configuration=cfg)).reshape(3, 3)
        out["engines"][name] = {"G": G, "R": A}
    return out
