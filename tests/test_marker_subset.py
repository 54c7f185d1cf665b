"""Patch markers on a node subset (speed): exact for rigid (RBE2) patches, refused otherwise."""
import numpy as np

from multibody.exudyn_model import MARKER_NODES_RBE2, marker_nodes


def _patch(n=60, seed=3):
    rng = np.random.default_rng(seed)
    P = np.column_stack([rng.uniform(-0.1, 0.1, n), rng.uniform(-0.06, 0.06, n), np.full(n, 1.5)])  # a flat pad
    w = rng.uniform(0.5, 1.5, n)
    return P, w / w.sum(), np.arange(n)


def _affine_basis(P, n_modes=7, seed=4):
    """Mode basis rows of a rigidly moving patch: u_i = t + Theta x_i per mode (linearised rigid motion)."""
    rng = np.random.default_rng(seed)
    B = np.zeros((3 * len(P), n_modes))
    for k in range(n_modes):
        t, th = rng.standard_normal(3), rng.standard_normal(3)
        B[:, k] = (t + np.cross(th, P)).ravel()
    return B


def test_rigid_patch_subset_gives_the_same_average_displacement_and_centroid():
    P, w, nodes = _patch()
    B = _affine_basis(P)
    sub, ws = marker_nodes(nodes, w, P, B, "RBE2")
    assert len(sub) == MARKER_NODES_RBE2 and np.all(ws > 0) and abs(ws.sum() - 1) < 1e-14
    assert np.allclose(ws @ P[sub], w @ P, rtol=0, atol=1e-15)
    U = B.reshape(len(P), 3, -1)
    assert np.abs(np.einsum("i,ijk->jk", ws, U[sub]) - np.einsum("i,ijk->jk", w, U)).max() < 1e-13 * np.abs(U).max()
    # the rotation of the rigid field is recovered from the subset: least squares of u = t + theta x x
    Xs = P[sub] - ws @ P[sub]
    for k in range(U.shape[2]):
        A = np.vstack([np.hstack([np.eye(3), -np.array([[0, -x[2], x[1]], [x[2], 0, -x[0]], [-x[1], x[0], 0]])])
                       for x in Xs])
        sol = np.linalg.lstsq(A, U[sub, :, k].ravel(), rcond=None)[0]
        X = P - w @ P
        Af = np.vstack([np.hstack([np.eye(3), -np.array([[0, -x[2], x[1]], [x[2], 0, -x[0]], [-x[1], x[0], 0]])])
                        for x in X])
        full = np.linalg.lstsq(Af, U[:, :, k].ravel(), rcond=None)[0]
        assert np.allclose(sol[3:], full[3:], rtol=1e-10, atol=1e-12)


def test_deforming_or_rbe3_patches_keep_every_node():
    P, w, nodes = _patch()
    B = _affine_basis(P)
    sub, ws = marker_nodes(nodes, w, P, B, "RBE3")
    assert len(sub) == len(nodes) and np.array_equal(ws, w)
    B2 = B.copy()
    B2[0, 0] += 1e-6 * np.abs(B).max()          # one node off the rigid motion: the patch deforms
    sub, ws = marker_nodes(nodes, w, P, B2, "RBE2")
    assert len(sub) == len(nodes)
