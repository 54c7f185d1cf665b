"""Linear constant-matrix structure body: the clamped RBE2 thrust structure as one
``ObjectGenericODE2`` in place of ``ObjectFFRFreducedOrder``.

Why it is the same model
------------------------
With the floating frame grounded (clamped structure, :mod:`multibody.exudyn_model`) the FFRF
reference node never moves, so every floating-frame inertia term is constant and the modal
equations of ``ObjectFFRFreducedOrder`` are the linear ones

    M_r q'' + D_r q' + K_r q = T^T M g_n + (marker forces),     M_r = T^T M T,  K_r = T^T K T,

``T`` the Craig-Bampton basis (``exudyn_model.cached_static_modes``), ``D_r = beta K_r`` (or the
modal design option), ``g_n`` gravity repeated over the FE nodes (Exudyn's ``LoadMassProportional``
on the FFRF body).  The super-element markers are linear in ``q`` as well (exudyn_model docstring):
for a patch with marker nodes ``i``, weights ``w_i``, ``p_i = x_i - x_avg``,

    u_c = sum w_i u_i,        theta = W^-1 sum w_i [p_i]x u_i,    u_i = T_i q,

i.e. ``[u_c; theta]_patch = R_patch q`` (:func:`patch_rigid_map`).  Stacking the ``6 n_p`` rows
of all gimbal and actuator patches, and adding the rows that pick the ``n_e`` fixed-interface
(eigenmode) coordinates, gives the change of coordinates

    p = A q,     A = [[R_s, R_e], [0, I]],      q = A^-1 p,

invertible when the static-mode block ``R_s`` is.  In Exudyn's RBE2 basis the static modes ARE
the patch rigid motions (unit translation of the weighted centroid, unit rotation about it, the
other interfaces held) and the eigenmodes vanish on the interfaces, with one sign: Exudyn maps a
rotation coordinate ``r`` to ``u_i = [p_i]x r = -r x p_i`` (``Trot = Skew(p)`` in
``ComputeHurtyCraigBamptonModes``), so the patch rotation is ``theta = -r``.  ``R_s`` is therefore
a signed permutation (-1 on the rotations) up to round-off and ``R_e = 0`` (both measured at
build, ``LinearBody.coordinate_check``), and ``p`` is ``q`` re-ordered with the rotations negated.  The equations in ``p`` are ``A^-T (M_r, D_r, K_r) A^-1`` and the load
``A^-T T^T M g_n``.

The coordinates ``p`` become nodes of the ``ObjectGenericODE2``:

- per engine, a ``NodeRigidBodyRxyz`` at the hardware gimbal point ``G`` whose 3 displacements
  are the gimbal patch's centroid translation ``u_c`` and whose 3 angles are the patch rotation
  ``theta``.  ``MarkerNodeRigid`` on it has position ``G + u_c`` (the FFRF marker's
  ``x_avg + o + sum w_i u_i`` with ``o = G - x_avg``: the offset is not rotated there either) and
  rotation ``Rxyz(theta)``.  The FFRF marker's rotation is ``exp([theta]x)``; the two agree to
  first order, ``log(Rxyz(a)) = a + 1/2 (a_2 a_3, -a_1 a_3, a_1 a_2) + O(|a|^3)`` (BCH of the three
  elementary rotations), a difference of ``|a|^2 / 2`` at most.  Neither is more right: the FE
  structure is linear, and its patch rotation has no finite-rotation meaning beyond first order.
  Measured on the static equilibrium (20 fixed-interface modes): core-stage-ambient, patch
  rotations 2.7e-5 rad, the two marker rotation matrices 8e-11 apart (``|a|^2/2`` = 3.7e-10), the
  gimbal angles 5.4e-11 rad (9e-6 relative) and the strokes 6e-13 m apart; core-stage-hotfire
  (1.9 MN per engine), patch rotations 6.3e-4 rad, matrices 7e-8 apart (``|a|^2/2`` = 2e-7),
  gimbal angles 2.7e-8 rad (3.6e-4 relative), strokes 3e-10 m.  Positions agree to round-off.
  The linearisation at the reference configuration (``q = 0``, what V6-V8 compare) does not see
  the term: its eigenvalues agree to 4e-10 (ambient) and 3e-9 (hot fire) relative;
- per actuator, a ``NodePoint`` at the attach patch centroid, its 3 displacements the
  centroid translation (``MarkerNodePosition`` = the FFRF ``MarkerSuperElementPosition``);
- one ``NodeGenericODE2``: the 3 rotations of every actuator patch (no marker needs them), then
  the ``n_e`` eigenmode coordinates.

The markers then cost a node access instead of a mode-basis evaluation per residual, and the
body's residual is two dense mat-vecs of the ``6 n_p + n_e`` coordinates.  Only clamped RBE2
structures have this form: an RBE3 structure's patches are not rigid (its marker rotation is not
a coordinate of the basis), and a free (flight) structure's floating frame moves.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sps

import exudyn as exu
import exudyn.itemInterface as eii
from exudyn.FEM import RoundMatrix

from masv.validation import ValidationError

#: ``build_exudyn_model(structure_body=...)`` choices.
STRUCTURE_BODIES = ("ffrf", "linear")
#: Largest accepted condition number of the coordinate change ``A`` (module docstring).
MAX_CONDITION = 1e8


def _interleaved(nodes: np.ndarray) -> np.ndarray:
    return (3 * np.asarray(nodes)[:, None] + np.arange(3)[None, :]).ravel()


def patch_rigid_map(basis: np.ndarray, nodes, w, P: np.ndarray) -> np.ndarray:
    """``(6, n_basis)``: centroid translation ``u_c = sum w_i u_i`` and rotation
    ``theta = W^-1 sum w_i [p_i]x u_i`` of a patch per unit basis coordinate (the super-element
    markers' formulas, exudyn_model docstring; ``w`` normalised)."""
    nodes = np.asarray(nodes)
    w = np.asarray(w, float)
    w = w / w.sum()
    X = P[nodes]
    p = X - w @ X
    Phi = basis[_interleaved(nodes)].reshape(len(nodes), 3, -1)            # (node, xyz, mode)
    trans = np.einsum("i,ijk->jk", w, Phi)
    W = np.einsum("i,ij,ik->jk", w, p, p)
    W = np.trace(W) * np.eye(3) - W                                         # sum w (|p|^2 I - p p^T)
    S = np.einsum("i,ijk->jk", w, np.cross(p[:, :, None], Phi, axisa=1, axisb=1, axisc=1))
    return np.vstack([trans, np.linalg.solve(W, S)])


@dataclass
class LinearBody:
    """The items of the linear structure body and its coordinate change (module docstring)."""

    obj: object                 # ObjectIndex of the ObjectGenericODE2
    engine_nodes: dict          # engine -> NodeRigidBodyRxyz (gimbal patch)
    actuator_nodes: dict        # actuator -> NodePoint (attach patch)
    generic_node: object        # NodeGenericODE2 (actuator patch rotations, eigenmodes)
    A: np.ndarray               # p = A q
    M: np.ndarray               # matrices in p
    K: np.ndarray
    D: np.ndarray | None
    force: np.ndarray
    coordinate_check: dict      # how far Exudyn's static-mode coordinates are from the patch motions


def reduced_matrices(fem, basis: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``T^T M T`` and ``T^T K T`` exactly as ``ObjectFFRFreducedOrderInterface`` forms them
    (sparse products, entries below 1e-13 of the largest set to zero)."""
    M = fem.GetMassMatrix(sparse=True)
    K = fem.GetStiffnessMatrix(sparse=True)
    Mr = basis.T @ M @ basis
    Kr = basis.T @ K @ basis
    RoundMatrix(Mr, 1e-13 * abs(Mr).max())
    RoundMatrix(Kr, 1e-13 * abs(Kr).max())
    return np.asarray(Mr), np.asarray(Kr)


def gravity_load(fem, basis: np.ndarray, g) -> np.ndarray:
    """``T^T M g_n``: the reduced gravity load (``g`` repeated over the FE nodes)."""
    M = sps.csr_matrix(fem.GetMassMatrix(sparse=True))
    gn = np.tile(np.asarray(g, float), M.shape[0] // 3)
    return basis.T @ (M @ gn)


def add_linear_body(mbs, fem, P: np.ndarray, engines: list, actuators: list, marker_patches: dict,
                    Mr: np.ndarray, Kr: np.ndarray, Dr: np.ndarray | None, g) -> LinearBody:
    """Add the linear structure body to ``mbs``.

    ``engines``: ``[(name, G)]``, ``actuators``: ``[name]``, ``marker_patches``: ``name ->
    (nodes, weights)`` of the marker of each patch (keys ``gimbal:<engine>``, ``attach:<actuator>``),
    the same nodes the FFRF markers use."""
    basis = np.asarray(fem.modeBasis["matrix"])
    nb = basis.shape[1]
    n_e = int(np.asarray(fem.eigenValues).size)
    n_s = nb - n_e
    rows = {k: patch_rigid_map(basis, *marker_patches[k], P) for k in marker_patches}
    eng_rows = [rows[f"gimbal:{e}"] for e, _ in engines]
    act_rows = [rows[f"attach:{a}"] for a in actuators]
    R = np.vstack(eng_rows + [r[:3] for r in act_rows] + [r[3:] for r in act_rows])
    if R.shape[0] != n_s:
        raise ValidationError("static_modes", f"the linear body needs 6 static modes per patch: "
                              f"{R.shape[0]} patch coordinates, {n_s} static modes")
    A = np.zeros((nb, nb))
    A[:n_s] = R
    A[n_s:, n_s:] = np.eye(n_e)
    Rs, Re = R[:, :n_s], R[:, n_s:]
    cond = float(np.linalg.cond(Rs))
    if not cond < MAX_CONDITION:
        raise ValidationError("structure_body", f"the patch motions do not determine the static modes "
                              f"(condition {cond:.3g}): the linear body needs rigid (RBE2) patches")
    # how far Exudyn's static modes are from the patch motions: the nearest signed permutation of R_s
    perm = np.argmax(np.abs(Rs), axis=1)
    Pm = np.zeros_like(Rs)
    Pm[np.arange(n_s), perm] = np.sign(Rs[np.arange(n_s), perm])
    check = {"condition": cond, "static_block_from_signed_permutation": float(np.abs(Rs - Pm).max()),
             "is_signed_permutation": bool(len(set(perm.tolist())) == n_s),
             "negated_coordinates": int(np.sum(Pm < 0)),
             "eigenmodes_on_patches": float(np.abs(Re).max() / max(np.abs(basis).max(), 1e-300))}
    B = np.linalg.solve(A, np.eye(nb))                                     # q = B p
    Mp = B.T @ Mr @ B
    Kp = B.T @ Kr @ B
    Mp, Kp = 0.5 * (Mp + Mp.T), 0.5 * (Kp + Kp.T)
    Dp = None if Dr is None else 0.5 * (B.T @ Dr @ B + (B.T @ Dr @ B).T)
    fp = B.T @ gravity_load(fem, basis, g) if np.any(g) else np.zeros(nb)

    eng_nodes, act_nodes = {}, {}
    for e, G in engines:
        eng_nodes[e] = mbs.AddNode(eii.NodeRigidBodyRxyz(referenceCoordinates=list(np.asarray(G, float)) + [0.0] * 3,
                                                         initialCoordinates=[0.0] * 6, initialVelocities=[0.0] * 6))
    for a in actuators:
        nodes, w = marker_patches[f"attach:{a}"]
        c = (np.asarray(w) / np.sum(w)) @ P[np.asarray(nodes)]
        act_nodes[a] = mbs.AddNode(eii.NodePoint(referenceCoordinates=list(c), initialCoordinates=[0.0] * 3,
                                                 initialVelocities=[0.0] * 3))
    n_g = 3 * len(actuators) + n_e
    gen = mbs.AddNode(eii.NodeGenericODE2(referenceCoordinates=[0.0] * n_g, initialCoordinates=[0.0] * n_g,
                                          initialCoordinates_t=[0.0] * n_g, numberOfODE2Coordinates=n_g))

    def mc(X):
        c = exu.MatrixContainer()
        c.SetWithDenseMatrix(X, useDenseMatrix=True)
        return c

    kw = {"dampingMatrix": mc(Dp)} if Dp is not None else {}
    obj = mbs.AddObject(eii.ObjectGenericODE2(nodeNumbers=list(eng_nodes.values()) + list(act_nodes.values()) + [gen],
                                              massMatrix=mc(Mp), stiffnessMatrix=mc(Kp), forceVector=list(fp),
                                              visualization=eii.VObjectGenericODE2(show=False), **kw))
    return LinearBody(obj, eng_nodes, act_nodes, gen, A, Mp, Kp, Dp, fp, check)
