"""Craig-Bampton components: reduced ``MAA``/``KAA`` over interface (b-set) and modal (q-set)
DoF, read and checked as pyyeti's ``cb.cbcheck`` checks them.

The component is given by an OP4 file with the two matrices (names as written, default ``MAA``,
``KAA``), its DoF list (``model.dofmap``: a USET OP2, or a ``grid,component`` CSV with component
0 for the scalar points of the q-set; :mod:`fem_models.io.dofmap`) and the bulk data that locates
the b-set grids and their CD frames (the b-set rows are in each grid's CD frame, as Nastran
writes them; they are turned to basic here).  The b-set must be whole grids (6 components each).

Checks (:func:`check_craig_bampton`; each failure names the matrix, the DoF and the size):

* b-set stiffness reproduces the rigid motions: ``|K_bb R_b| <= RIGID_TOL |K_bb| |R_b|`` (``R_b``
  the rigid motions of the b-set grids in basic) and ``K_bq = 0``;
* the q-set is a set of fixed-interface modes: ``K_qq`` diagonal, ``M_qq = I`` (unit modal mass),
  eigenvalues >= 0, to :data:`CB_TOL` of the diagonal;
* the rigid-body mass at the interface ``R_b^T M_bb R_b`` (about the basic origin) is positive
  definite with an isotropic translational block (the component's mass ``m``), giving ``m``, the
  centre of mass and the inertia about it.

Both formulations take a checked component through :mod:`fem_models.io.cb_mesh` (an exact change
of coordinates to a mesh of 3-DoF nodes: the b-set grids as rigid triads, the q-set on modal nodes).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from masv.validation import ValidationError

RIGID_TOL = 1e-8
CB_TOL = 1e-6


@dataclass(frozen=True)
class CraigBampton:
    """A Craig-Bampton component (module docstring): b-set rows first (6 per grid, basic), then
    the q-set; model units."""

    M: np.ndarray
    K: np.ndarray
    bgrids: np.ndarray        # (nb,) ids
    xyz: np.ndarray           # (nb, 3) basic
    qids: np.ndarray          # (nq,) scalar point ids

    @property
    def nb(self) -> int:
        return 6 * self.bgrids.size


def from_rows(M, K, dmap_grid, dmap_comp, bulk, where: str = "model.dofmap") -> CraigBampton:
    """Order the rows (grids' 6 components first, ids as listed; scalar points after) and turn the
    b-set to basic with the bulk data's CD frames (``bulk``: :class:`~fem_models.io.gset.GsetBulk`)."""
    M, K = (np.asarray(A.toarray() if hasattr(A, "toarray") else A, float) for A in (M, K))
    if M.shape != K.shape or M.shape[0] != dmap_grid.size:
        raise ValidationError(where, f"the DoF list has {dmap_grid.size} rows, the matrices are {M.shape} and {K.shape}")
    pos = {int(g): k for k, g in enumerate(bulk.ids)}
    spoints = set(int(s) for s in bulk.spoints)
    bg = []
    for g, c in zip(dmap_grid, dmap_comp):
        if c == 0:
            if int(g) not in spoints:
                raise ValidationError(where, f"scalar point {int(g)} of the q-set is not an SPOINT of the bulk data")
        elif int(g) not in pos:
            raise ValidationError(where, f"b-set grid {int(g)} is not a GRID of the bulk data")
        elif int(g) not in bg:
            bg.append(int(g))
    rows = {(int(g), int(c)): k for k, (g, c) in enumerate(zip(dmap_grid, dmap_comp))}
    order = []
    for g in bg:
        miss = [c for c in range(1, 7) if (g, c) not in rows]
        if miss:
            raise ValidationError(where, f"b-set grid {g} lacks components {miss}: the b-set must be whole grids (123456)")
        order += [rows[(g, c)] for c in range(1, 7)]
    q = [k for k, c in enumerate(dmap_comp) if c == 0]
    order += q
    P = np.array(order)
    M, K = M[np.ix_(P, P)], K[np.ix_(P, P)]
    T = np.eye(M.shape[0])
    for k, g in enumerate(bg):
        Tg = bulk.T[pos[g]]
        T[6 * k:6 * k + 3, 6 * k:6 * k + 3] = Tg
        T[6 * k + 3:6 * k + 6, 6 * k + 3:6 * k + 6] = Tg
    xyz = bulk.xyz[[pos[g] for g in bg]]
    return CraigBampton(T @ M @ T.T, T @ K @ T.T, np.array(bg), xyz, np.asarray(dmap_grid)[q].astype(np.int64))


def rigid_b(cb: CraigBampton, ref=(0.0, 0.0, 0.0)) -> np.ndarray:
    """(nb, 6) rigid motions of the b-set grids about ``ref`` (basic)."""
    R = np.zeros((cb.nb, 6))
    for k, x in enumerate(cb.xyz):
        d = x - np.asarray(ref, float)
        R[6 * k:6 * k + 3, :3] = np.eye(3)
        R[6 * k:6 * k + 3, 3:] = -np.array([[0, -d[2], d[1]], [d[2], 0, -d[0]], [-d[1], d[0], 0]])
        R[6 * k + 3:6 * k + 6, 3:] = np.eye(3)
    return R


def check_craig_bampton(cb: CraigBampton, mass: str = "MAA", stiffness: str = "KAA") -> dict:
    """The checks of the module docstring; returns the measured values."""
    nb = cb.nb
    R = rigid_b(cb)
    Kbb, Kbq, Kqq = cb.K[:nb, :nb], cb.K[:nb, nb:], cb.K[nb:, nb:]
    Mqq = cb.M[nb:, nb:]
    kscale = np.abs(Kbb).sum(axis=1).max()
    res = np.abs(Kbb @ R).max(axis=0) / (kscale * np.abs(R).max(axis=0))
    if res.max() > RIGID_TOL:
        k = int(np.argmax(np.abs(Kbb @ R).max(axis=1)))
        raise ValidationError(f"model.{stiffness}", f"{stiffness}: the b-set stiffness resists a rigid-body motion "
                                                    f"(relative residual {res.max():.2e} > {RIGID_TOL:g}; worst row grid "
                                                    f"{int(cb.bgrids[k // 6])} component {k % 6 + 1} in basic): wrong "
                                                    "DoF list, CD frames or geometry")
    out = {"rigid_residual": float(res.max())}
    if cb.qids.size:
        d = np.diag(Kqq)
        off = np.abs(Kqq - np.diag(d)).max() / max(np.abs(d).max(), 1e-300)
        coupling = np.abs(Kbq).max() / max(kscale, 1e-300)
        mq = np.abs(Mqq - np.eye(cb.qids.size)).max()
        for bad, what in ((off > CB_TOL, f"the q-set stiffness is not diagonal (max off-diagonal {off:.2e} of the "
                                         "largest eigenvalue)"),
                          (coupling > CB_TOL, f"the b-set and q-set are coupled in stiffness ({coupling:.2e}): not "
                                              "fixed-interface modes"),
                          (mq > CB_TOL, f"the q-set mass is not the identity (max |M_qq - I| = {mq:.2e}): the modes "
                                        "must be mass-normalised"),
                          (d.min() < -CB_TOL * np.abs(d).max(), f"negative modal stiffness {d.min():.3e}")):
            if bad:
                raise ValidationError(f"model.{stiffness if 'stiffness' in what or 'coupled' in what else mass}",
                                      f"{stiffness if 'mass' not in what else mass}: {what}")
        out.update(q_offdiagonal=float(off), bq_coupling=float(coupling), q_mass=float(mq),
                   q_frequencies_hz=np.sqrt(np.clip(d, 0, None)) / (2 * np.pi))
    Mr = R.T @ cb.M[:nb, :nb] @ R
    m = float(np.mean(np.diag(Mr)[:3]))
    iso = np.abs(Mr[:3, :3] - m * np.eye(3)).max() / max(m, 1e-300)
    if m <= 0 or iso > CB_TOL or np.linalg.eigvalsh(0.5 * (Mr + Mr.T)).min() <= 0:
        raise ValidationError(f"model.{mass}", f"{mass}: the rigid-body mass at the interface is not that of a body "
                                               f"(translational mass {np.diag(Mr)[:3]}, anisotropy {iso:.2e})")
    cg = np.array([Mr[1, 5], Mr[2, 3], Mr[0, 4]]) / m        # the block Mr[:3, 3:] = -m [c]x
    out.update(mass=m, cg=cg, rigid_mass=Mr, anisotropy=float(iso))
    return out
