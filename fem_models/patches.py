"""Patch kinematics: how an interface patch of mesh nodes moves as one point (SPEC 6.2).

Two models (``StructureSpec.patch_model``):

``"rigid"`` (default, RBE2-like fitting)
    Every node of the patch is slaved to a master point at the weighted centroid ``c``:
    ``u_i = u_P + theta_P x d_i = u_P - [d_i]x theta_P``, ``d_i = x_i - c``.  This is the
    kinematics of the RBE2 static modes of Exudyn's ``ComputeHurtyCraigBamptonModes`` (a rigid
    interface), so the modal model and the Craig-Bampton model agree.  It stiffens the patch.
``"rbe3"`` (weighted average, non-stiffening; Exudyn's ``MarkerSuperElementRigid/Position``)
    ``u_P = sum w_i u_i``, ``theta_P = A^-1 sum w_i d_i x u_i``,
    ``A = sum w_i (|d_i|^2 I - d_i d_i^T)``.

Both give the same ``u_P``, ``theta_P`` for a rigid motion of the patch (a test checks it).
"""
from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from masv.physics import skew  # noqa: F401 (also imported from here)
from masv.validation import ValidationError

from .mesh import NodeSet


def patch_offsets(ns: NodeSet, nodes: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Weighted centroid ``c`` (3,) and offsets ``d_i = x_i - c`` (k, 3) of a node set."""
    c = ns.centroid(nodes)
    return c, nodes[ns.nodes] - c


def rbe3_matrix(ns: NodeSet, nodes: np.ndarray) -> np.ndarray:
    """``A = sum w_i (|d_i|^2 I - d_i d_i^T)`` (3x3); ValidationError if singular (collinear nodes)."""
    _, d = patch_offsets(ns, nodes)
    w = ns.weights
    A = np.sum(w * np.sum(d * d, axis=1)) * np.eye(3) - (w[:, None] * d).T @ d
    ev = np.linalg.eigvalsh(A)
    if ev.min() <= 1e-10 * max(ev.max(), 1e-300):
        raise ValidationError(f"node_sets[{ns.name}]", "collinear patch: needs >= 3 non-collinear nodes for a rotation")
    return A


def rbe3_rows(ns: NodeSet, nodes: np.ndarray) -> sp.csr_matrix:
    """Rows (6, 3n) mapping structure DoFs to ``[u_P; theta_P]`` by the weighted average (RBE3)."""
    n = nodes.shape[0]
    _, d = patch_offsets(ns, nodes)
    A_inv = np.linalg.inv(rbe3_matrix(ns, nodes))
    rows, cols, vals = [], [], []
    for i, w, di in zip(ns.nodes, ns.weights, d):
        blk = np.zeros((6, 3))
        blk[:3] = w * np.eye(3)
        blk[3:] = A_inv @ (w * skew(di))
        r, c = np.nonzero(np.ones((6, 3)))
        rows.append(r)
        cols.append(3 * i + c)
        vals.append(blk[r, c])
    return sp.csr_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))), shape=(6, 3 * n))


def rigid_slave_blocks(ns: NodeSet, nodes: np.ndarray) -> np.ndarray:
    """Per patch node the (3, 6) block ``[I, -[d_i]x]`` of ``u_i = u_P + theta_P x d_i``, shape (k, 3, 6)."""
    _, d = patch_offsets(ns, nodes)
    blocks = np.zeros((d.shape[0], 3, 6))
    blocks[:, :, :3] = np.eye(3)
    for k, di in enumerate(d):
        blocks[k, :, 3:] = -skew(di)
    return blocks
