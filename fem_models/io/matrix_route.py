"""The matrix route for any element set: g-set K and M + bulk data -> 3-DoF mesh (StructureMesh).

Steps (every one checked, every refusal names the card, the grid and what is supported):

1. K and M of the g-set (OP4 ``KGG``/``MGG`` or DMIG in a bulk file) in the grids' CD frames,
   turned to basic (:func:`fem_models.io.gset.to_basic`).  The g-set order is Nastran's (ids
   ascending) or, when the GRID cards are not in id order, the order of the cards (MYSTRAN's):
   the one whose stiffness does not resist the six rigid motions (relative residual below
   :data:`RIGID_TOL`) is taken, and named in the provenance.
2. RBE2 applied (``u_g = G u_n``; the matrices must be the g-set, before the MPCs: checked by
   their size), SPC'd components removed (rotations of any grid; translations only on grids of
   the clamp, all three, which the clamp then holds).
3. Exact static condensation of the massless DoF: the rotations of every grid that is not a
   single-grid interface, the translations of grids without mass, scalar points.  Lumped bar and
   shell mass (MYSTRAN's, Nastran's default) has no rotational inertia, so the condensation
   changes no eigenvalue and no static deflection.  Components with neither stiffness nor mass
   (shell drilling, unconnected grids: what AUTOSPC holds) are dropped.  A condensed DoF that
   carries mass (a CONM2 inertia or coupled mass on a grid that is not an interface) is refused.
4. Single-grid interfaces (``grid = N`` in the interface: a gimbal or actuator attach point, the
   independent grid of an RBE2 spider, possibly with a CONM2) keep their 6 DoF as a rigid triad of
   three mesh nodes around the grid (``u_i = u_G + theta_G x d_i``, ``d_i`` at 120 deg, radius
   :data:`TRIAD_RADIUS` x the model size): the grid's 6 x 6 (and coupling) rows are mapped with the
   pseudo-inverse of that rigid map, so a rigid patch on the triad (the project's patch model
   ``"rigid"``) gives back the grid's matrices exactly.  The triad's three deformation directions
   carry neither stiffness nor mass: the patch must be rigid (``patch_model = "rbe3"`` is refused
   by the semi-definite check of the assembled system).
"""
from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from masv.validation import ValidationError

from .gset import GsetBulk, _cards, _ints, in_input_order, read_gset_bulk, rigid_motions, to_basic
from .nastran import split_cards

RIGID_TOL = 1e-8
TRIAD_RADIUS = 0.05
#: A condensed DoF carries mass when its mass column exceeds this fraction of the largest entry.
MASS_TOL = 1e-12


def gset_order(model: GsetBulk, K, where: str = "model.matrices") -> tuple:
    """``(model, residual)`` with the g-set order whose K is rigid-body free (module docstring)."""
    if K.shape[0] != model.size:
        n_sp = model.spoints.size
        raise ValidationError(where, f"the matrices are {K.shape[0]} x {K.shape[1]}, the g-set of the bulk data has "
                                     f"{model.size} rows ({model.ids.size} grids x 6 + {n_sp} scalar points): give the "
                                     "g-set matrices (KGG/MGG, before SPCs and MPCs; the RBE2s are applied here)")
    tried = []
    candidates = [model]
    seq = in_input_order(model)
    if seq.dof.shape == model.dof.shape and np.any(seq.dof != model.dof):
        candidates.append(seq)
    for m in candidates:
        Kb = to_basic(K, m)
        R = _rigid_with_spoints(rigid_motions(m), Kb, m)
        scale = abs(Kb).sum(axis=1).max()
        res = np.abs(Kb @ R).max(axis=0) / (scale * np.abs(R).max(axis=0))
        if res.max() <= RIGID_TOL:
            return m, float(res.max()), Kb
        tried.append((m.order, float(res.max()), int(np.argmax(np.abs(Kb @ R).max(axis=1))), m))
    order, worst, k, m = min(tried, key=lambda t: t[1])
    g, c = m.dof[k]
    raise ValidationError(where, f"the stiffness resists a rigid-body motion in every g-set order tried "
                                 f"({', '.join(f'{o}: {r:.2e}' for o, r, _, _ in tried)} > {RIGID_TOL:g}; worst row "
                                 f"grid {int(g)} component {int(c)}): the matrices do not belong to this bulk data, "
                                 "or are not in the grids' CD frames, or hold a grounded spring")


def _rigid_with_spoints(R: np.ndarray, Kb, model: GsetBulk) -> np.ndarray:
    """Rigid motions with the scalar points following the grids statically (a scalar point between
    two springs moves with them): ``r_s = -K_ss^+ K_sg r_g``."""
    s = np.flatnonzero(model.dof[:, 1] == 0)
    if s.size == 0:
        return R
    g = np.flatnonzero(model.dof[:, 1] > 0)
    Kss = Kb[s][:, s].toarray()
    R = R.copy()
    R[s] = -np.linalg.pinv(Kss) @ (Kb[s][:, g] @ R[g])
    return R


def _constrained(model: GsetBulk, keep: np.ndarray, clamp: set, where: str) -> np.ndarray:
    """n-set positions (into ``keep``) that survive the SPCs (module docstring, step 2)."""
    pos = {int(g): k for k, g in enumerate(model.ids)}
    row = {(int(g), int(c)): k for k, (g, c) in enumerate(model.dof)}
    held = set()
    for g, comps in sorted(model.spc.items()):
        cs = {int(c) for c in comps if c != "0"} or ({0} if g in set(model.spoints.tolist()) else set())
        if g not in pos:
            if cs == {0}:
                held.add(row[(g, 0)])
                continue
            raise ValidationError(f"{where}:SPC1", f"id {g} is not a grid of the bulk data")
        tr, rot = cs & {1, 2, 3}, cs & {4, 5, 6}
        if tr and (tr != {1, 2, 3} or g not in clamp):
            raise ValidationError(f"{where}:SPC1", f"grid {g} components {comps}: translations may be held only all "
                                                   "three and on a grid of the interface's clamp (the clamp holds them)")
        if rot and rot != {4, 5, 6} and model.cd[pos[g]] != 0:
            raise ValidationError(f"{where}:SPC1", f"grid {g} components {comps} in its CD = {model.cd[pos[g]]}: partial "
                                                   "rotations are supported on grids displaced in basic (CD = 0) only")
        held.update(row[(g, c)] for c in rot)
    return np.array([j for j, k in enumerate(keep) if int(k) not in held], dtype=np.int64)


def _null_free_basis(K, M, grid: np.ndarray, o: np.ndarray) -> tuple:
    """Per grid, the directions of the condensed DoF ``o`` that carry stiffness or mass (the others,
    e.g. shell drilling or an unconnected grid, are what AUTOSPC holds): ``(B, dropped)``, ``B``
    block-diagonal (n_o x n_kept) with orthonormal blocks."""
    Ko, Mo = K[:, o].tocsc(), M[:, o].tocsc()
    ks, ms = max(abs(K).max(), 1e-300), max(abs(M).max(), 1e-300)
    G = ((Ko.T @ Ko) / ks ** 2 + (Mo.T @ Mo) / ms ** 2).tocsr()
    rows, cols, vals, col, dropped = [], [], [], 0, 0
    order = np.argsort(grid[o], kind="stable")
    starts = np.flatnonzero(np.r_[True, np.diff(grid[o][order]) != 0])
    for grp in np.split(order, starts[1:]):
        w, V = sla.eigh(G[grp][:, grp].toarray())
        good = w > 1e-20 * max(w.max(), 1e-300) if w.max() > 1e-28 else np.zeros(w.size, bool)
        dropped += int((~good).sum())
        for v in V[:, good].T:
            rows.extend(grp.tolist())
            cols.extend([col] * grp.size)
            vals.extend(v.tolist())
            col += 1
    return sp.csr_matrix((vals, (rows, cols)), shape=(o.size, col)), dropped


def condense(K, M, labels: np.ndarray, keep6: set, clamp: set, where: str = "model.matrices") -> dict:
    """Exact static condensation of the massless DoF (module docstring, step 3).

    ``labels`` (n, 2): grid id and component (basic) of each row of K, M.  Returns ``t`` (the rows
    kept), ``K``, ``M`` on them, and what was condensed and dropped."""
    grid, comp = labels[:, 0], labels[:, 1]
    Ma = abs(M).tocsc()
    mscale = Ma.max()
    colmass = np.asarray(Ma.max(axis=0).todense()).ravel()
    massive = {int(g) for g in grid[(comp >= 1) & (comp <= 3) & (colmass > MASS_TOL * mscale)]}
    keep = np.array([(g in keep6) or (1 <= c <= 3 and (g in massive or g in clamp)) for g, c in zip(grid, comp)])
    t, o = np.flatnonzero(keep), np.flatnonzero(~keep)
    B, dropped = _null_free_basis(K, M, grid, o)
    MoB = (M[:, o] @ B).tocsc()
    heavy = np.asarray(abs(MoB).max(axis=0).todense()).ravel() > MASS_TOL * mscale
    if np.any(heavy):
        j = int(np.flatnonzero(heavy)[0])
        r = o[int(np.argmax(np.abs(B[:, j].toarray()).ravel()))]
        gl = sorted({int(grid[o[i]]) for i in np.flatnonzero(abs(B[:, heavy]).sum(axis=1).A.ravel() > 0)})
        raise ValidationError(where, f"grid {int(grid[r])} component {int(comp[r])} carries mass ({int(heavy.sum())} "
                                     f"such directions on grids {gl[:10]}): only massless DoF are condensed "
                                     "exactly; supported: lumped mass without rotational inertia on the grids that "
                                     "are not interfaces, a CONM2 with inertia on a single-grid interface")
    Koo = (B.T @ K[o][:, o] @ B).tocsc()
    Kot = (B.T @ K[o][:, t]).toarray()
    X = _solve_spd(Koo, Kot, grid[o], comp[o], B, where)
    Kc = K[t][:, t].toarray() - K[t][:, o] @ (B @ X)
    Kc = 0.5 * (Kc + Kc.T)
    return {"t": t, "K": sp.csr_matrix(Kc), "M": M[t][:, t].tocsr(), "condensed": int(B.shape[1]),
            "dropped": dropped, "recover": -(B @ X)}


def _solve_spd(Koo, rhs, grid, comp, B, where: str) -> np.ndarray:
    """``Koo^-1 rhs`` by PARDISO's Cholesky (all columns in one call); a matrix that is not
    positive definite is a mechanism of the condensed DoF, named by the grid of its smallest
    pivot (SuperLU's, for the message only)."""
    from ..pardiso import PardisoCholesky
    if Koo.shape[0] == 0:
        return np.zeros((0, rhs.shape[1]))
    try:
        f = PardisoCholesky(Koo)
    except ValidationError:
        lu = spla.splu(Koo.tocsc())
        piv = np.abs(lu.U.diagonal())
        j = int(lu.perm_c[int(np.argmin(piv))])
        r = int(np.argmax(np.abs(B[:, j].toarray()).ravel()))
        raise ValidationError(where, f"the condensed DoF form a mechanism (a pivot {piv.min() / piv.max():.1e} of the "
                                     f"largest) near grid {int(grid[r])} component {int(comp[r])}: a rotation without "
                                     "stiffness that is coupled to others; hold it with an SPC or connect it") from None
    try:
        return f.solve(rhs)
    finally:
        f.close()


def triad_offsets(radius: float) -> np.ndarray:
    """(3, 3) offsets of a triad's nodes from its grid: radius ``radius`` in the basic x-y plane,
    at 90, 210 and 330 deg (centroid on the grid)."""
    a = np.radians([90.0, 210.0, 330.0])
    return radius * np.column_stack([np.cos(a), np.sin(a), np.zeros(3)])


def triad_map(radius: float) -> np.ndarray:
    """(6, 9) ``R^+``: the grid's ``[u; theta]`` from its triad's nine translations (exact on rigid
    triad motions ``u_i = u + theta x d_i``)."""
    R = np.zeros((9, 6))
    for k, d in enumerate(triad_offsets(radius)):
        R[3 * k:3 * k + 3, :3] = np.eye(3)
        R[3 * k:3 * k + 3, 3:] = -np.array([[0, -d[2], d[1]], [d[2], 0, -d[0]], [-d[1], d[0], 0]])
    return np.linalg.solve(R.T @ R, R.T)


def read_gset_matrices(interface, where: str = "model.matrices") -> tuple:
    """The g-set M and K the interface names: OP4 (``model.matrices``) or DMIG cards of a bulk file
    (any other suffix), by their names as written in the interface."""
    from .nastran import read_matrices
    path = interface.model["matrices"]
    mass, stiff = interface.names["mass"], interface.names["stiffness"]
    mass, stiff = interface.names.get("mass:written", mass), interface.names.get("stiffness:written", stiff)
    if path.suffix.lower() != ".op4":
        return _dmig(path, mass, stiff, where)
    return read_matrices(path, mass, stiff)


def _dmig(path, mass: str, stiff: str, where: str) -> tuple:
    """DMIG matrices as g-set-labelled DataFrames -> (M, K, labels) handled by :func:`gset_mesh`."""
    from ._pyyeti import nastran
    bulk, _, _ = nastran()
    if not path.is_file():
        raise ValidationError(where, f"file not found: {path}")
    try:
        d = bulk.rddmig(str(path), expanded=True, square=True)
    except Exception as exc:
        raise ValidationError(where, f"{path.name}: not an OP4 file (suffix) and its DMIG cards cannot be read "
                                     f"({type(exc).__name__}: {exc})") from None
    names = {k.upper(): v for k, v in d.items()}
    out = []
    for key, name in (("mass", mass), ("stiffness", stiff)):
        if name.upper() not in names:
            raise ValidationError(f"model.{key}", f"no DMIG {name!r} in {path.name}; it holds {sorted(names) or 'none'}")
        out.append(names[name.upper()])
    return tuple(out)


def _labelled(df, model: GsetBulk, what: str) -> sp.csr_matrix:
    """A DMIG DataFrame (rows/columns labelled id, component) on the g-set rows of ``model``."""
    row = {(int(g), int(c)): k for k, (g, c) in enumerate(model.dof)}
    labels = [(int(g), int(c)) for g, c in df.index]
    bad = [lab for lab in labels if lab not in row]
    if bad:
        raise ValidationError(f"model.{what}", f"DMIG rows {bad[:5]} are not grid components or scalar points of the "
                                               "bulk data")
    idx = np.array([row[lab] for lab in labels])
    A = sp.coo_matrix(df.to_numpy(float))
    return sp.csr_matrix((A.data, (idx[A.row], idx[A.col])), shape=(model.size, model.size))


def check_mass(M, labels: np.ndarray, where: str = "model.mass") -> None:
    """The mass on the DoF the mesh keeps must be positive definite: the massless DoF were
    condensed, so a zero (or negative) mass eigenvalue left here is not legitimate (e.g. an
    under-integrated element mass, or a CONM2 inertia that is not positive definite).  The error
    gives how many, and the grids and components the worst of them moves."""
    from .inertia import inertia
    n = M.shape[0]
    pos, neg, pert = inertia(M)
    bad = n - pos
    if bad == 0 and pert == 0:
        return
    Md = M.toarray() if n <= 4000 else None
    if Md is None:
        raise ValidationError(where, f"the mass on the kept DoF has {bad} zero or negative eigenvalues (of {n}): "
                                     "supported: positive definite mass on the translations of the grids that carry "
                                     "mass and on the single-grid interfaces")
    w, V = np.linalg.eigh(Md)
    k = np.flatnonzero(w <= 1e-12 * np.abs(w).max())
    v = np.abs(V[:, k[0]]) if k.size else np.abs(V[:, 0])
    top = np.argsort(v)[::-1][:3]
    dofs = ", ".join(f"grid {int(labels[r, 0])} component {int(labels[r, 1])}" for r in top)
    raise ValidationError(where, f"the mass on the kept DoF has {max(bad, k.size)} zero or negative eigenvalues (of {n}; "
                                 f"lowest {w.min():.3e}); the first moves mostly {dofs}: supported: positive definite "
                                 "mass (lumped or consistent) once the massless DoF are condensed; check CONM2 "
                                 "inertias (the 3 x 3 must be positive definite) and element mass integration")


#: Cards that carry mass besides those :func:`bulk_mass` integrates: with any of them present the
#: bulk data's mass is not computed (V3 then has no reference).
_OTHER_MASS = ("CONM1", "CMASS1", "CMASS2", "CMASS3", "CMASS4", "PCOMP", "PCOMPG", "CHEXA", "CPENTA", "CTETRA",
               "CQUAD8", "CTRIA6", "CSHEAR", "CTUBE", "PBARL", "PBEAML", "MAT2", "MAT8", "MAT9")


def bulk_mass(path) -> float | None:
    """The structure's mass from its bulk data alone, independent of the mass matrix:
    ``rho t A + NSM A`` of every CQUAD4/CTRIA3 (PSHELL; flat area from the basic grid positions),
    ``rho A L + NSM L`` of every CBAR/CBEAM/CROD (PBAR/PBEAM/PROD) and the CONM2 masses; ``None``
    when other mass-bearing cards are present (:data:`_OTHER_MASS`)."""
    path = Path(path)
    text = re.split(r"^\s*BEGIN\s+BULK.*$", path.read_text(encoding="utf-8", errors="replace"), maxsplit=1,
                    flags=re.I | re.M)[-1]
    groups = split_cards(text)
    if groups is None or any(n in groups for n in _OTHER_MASS):
        return None
    model = read_gset_bulk(path)
    pos = {int(g): k for k, g in enumerate(model.ids)}

    def num(v):
        return 0.0 if v in ("", None) else float(v)
    rho = {int(c[1]): num(c[5] if len(c) > 5 else 0.0) for c in _cards(groups, "MAT1", "")}
    props = {}
    for c in _cards(groups, "PSHELL", ""):
        props[int(c[1])] = rho.get(int(num(c[2])), 0.0) * num(c[3]) + num(c[8] if len(c) > 8 else 0.0)
    for name, a_at, nsm_at in (("PBAR", 3, 7), ("PBEAM", 3, 8), ("PROD", 3, 6)):
        for c in _cards(groups, name, ""):
            props[int(c[1])] = rho.get(int(num(c[2])), 0.0) * num(c[a_at]) + num(c[nsm_at] if len(c) > nsm_at else 0.0)
    m = 0.0
    for name in ("CQUAD4", "CTRIA3", "CBAR", "CBEAM", "CROD"):
        for c in _cards(groups, name, ""):
            k = {"CQUAD4": 4, "CTRIA3": 3}.get(name, 2)
            x = model.xyz[[pos[g] for g in _ints(c, 3)[:k]]]
            if k == 4:
                size = 0.5 * np.linalg.norm(np.cross(x[2] - x[0], x[3] - x[1]))
            elif k == 3:
                size = 0.5 * np.linalg.norm(np.cross(x[1] - x[0], x[2] - x[0]))
            else:
                size = float(np.linalg.norm(x[1] - x[0]))
            m += props.get(int(c[2]), 0.0) * size
    m += sum(num(c[4]) for c in _cards(groups, "CONM2", ""))
    return m


def claim_grids(owner: dict, name: str, ids, where: str) -> None:
    """Record the grids ``ids`` of patch ``name`` in ``owner`` ({grid: patch}); a grid already in
    another patch is refused, naming it and both patches."""
    for g in ids:
        if g in owner:
            raise ValidationError(where, f"overlapping patches: grid {g} is also in {owner[g]!r}")
        owner[g] = name
