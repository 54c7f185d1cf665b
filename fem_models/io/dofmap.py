"""DoF maps of Nastran matrices: which (grid, component) each row of an OP4 matrix is.

An OP4 matrix carries no row labels.  Its rows are those of a Nastran displacement set, in the
internal order: the g-set (every grid's 6 components, scalar points 1 each), or a subset of it
such as the a-set (what remains after SPCs, MPCs and OMITs; for a solid model with AUTOSPC, the
translations of the grids).  The map comes from one of:

* an OP2 file with the ``USET`` (``USETTAB``) table (NAS2CAM-style output): the rows of the named
  set ``dofmap_set`` (``"g"``, ``"a"``, ``"f"``, ...), via pyyeti's ``rdn2cop2`` and
  ``n2p.mksetpv``;
* an OP2 file with ``EQEXIN`` + ``BGPDT`` only (any ``PARAM,POST,-1`` run): the g-set, via
  pyyeti's ``rdpostop2`` (then ``dofmap_set`` must be ``"g"``);
* a CSV file ``grid,component`` (header line, one line per matrix row; component 1-6 for grids, 0
  for scalar points).

:func:`solid_translations` checks the map against the matrices (size, duplicates, components,
grids of the bulk data) and returns M and K on the translations of the bulk grids in the mesh
order (ids ascending, x y z each); rows of other components must carry no mass and no stiffness.
"""
from __future__ import annotations

import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import scipy.sparse as sp

from masv.validation import ValidationError

from ._pyyeti import nastran

#: Nastran displacement-set letters a map may name (``pyyeti.nastran.n2p.mksetpv``).
SETS = ("g", "n", "f", "a", "s", "o", "m", "t", "q", "c", "b", "l", "r", "e", "p")


@dataclass(frozen=True)
class DofMap:
    """Row ``k`` of the matrices is component ``comp[k]`` (1-6; 0 for a scalar point) of grid ``grid[k]``."""

    grid: np.ndarray
    comp: np.ndarray
    source: str

    @property
    def size(self) -> int:
        return int(self.grid.size)


def _csv(path: Path, where: str) -> DofMap:
    lines = [ln.strip() for ln in path.read_text(encoding="utf-8").splitlines() if ln.strip() and not ln.startswith("#")]
    if not lines or [h.strip().lower() for h in lines[0].split(",")] != ["grid", "component"]:
        raise ValidationError(where, f"{path.name}: expected a CSV with the header 'grid,component'")
    rows = []
    for k, ln in enumerate(lines[1:], start=2):
        parts = [p.strip() for p in ln.split(",")]
        try:
            g, c = (int(p) for p in parts)
        except ValueError:
            raise ValidationError(where, f"{path.name} line {k}: expected two integers 'grid,component', got {ln!r}") from None
        rows.append((g, c))
    a = np.array(rows, dtype=np.int64).reshape(-1, 2)
    return DofMap(a[:, 0], a[:, 1], f"{path.name} (CSV)")


def _op2(path: Path, dset: str, where: str) -> DofMap:
    _, op2, _ = nastran()
    from pyyeti.nastran import n2p                  # already imported by op2 (print options restored)
    try:
        o = op2.OP2(str(path))
        names = [str(n).upper() for n in o.dbnames]
        o._fileh.close()
    except Exception as exc:                        # pyyeti raises bare exceptions on bad files
        raise ValidationError(where, f"{path.name}: not a readable OP2 file ({exc})") from exc
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", FutureWarning)
        if any(n.startswith("USET") for n in names):
            o = op2.OP2(str(path))
            try:
                uset = o.rdn2cop2()["uset"][0]      # the residual's USET with every set bit
            finally:
                o._fileh.close()
            kind = "USET"
        elif any(n.startswith("EQEXIN") for n in names):
            if dset != "g":
                raise ValidationError(f"{where}_set", f"{path.name} has EQEXIN but no USET table: it maps the g-set "
                                                      f"only, got dofmap_set = {dset!r} (write the USET table, e.g. "
                                                      "with NAS2CAM, or give a grid,component CSV)")
            uset = op2.rdpostop2(str(path))["uset"]
            kind = "EQEXIN + BGPDT"
        else:
            raise ValidationError(where, f"{path.name}: no USET or EQEXIN table (tables: {names})")
    pv = np.asarray(n2p.mksetpv(uset, "p", dset), bool)
    if not pv.any():
        raise ValidationError(f"{where}_set", f"the {dset}-set of {path.name} is empty")
    idx = uset.index[pv]
    grid = np.array([int(i) for i, _ in idx], dtype=np.int64)
    comp = np.array([int(c) for _, c in idx], dtype=np.int64)
    return DofMap(grid, comp, f"{path.name} ({kind}, {dset}-set)")


def read_dof_map(path, dset: str = "g", where: str = "model.dofmap") -> DofMap:
    """Read a DoF map (module docstring) and check its rows: components 0-6, no duplicates."""
    path = Path(path)
    if not path.is_file():
        raise ValidationError(where, f"file not found: {path}")
    if dset not in SETS:
        raise ValidationError(f"{where}_set", f"expected one of the Nastran sets {list(SETS)}, got {dset!r}")
    if path.suffix.lower() == ".csv":
        if dset != "g":
            raise ValidationError(f"{where}_set", "a CSV map lists its rows itself: leave dofmap_set out")
        m = _csv(path, where)
    elif path.suffix.lower() == ".op2":
        m = _op2(path, dset, where)
    else:
        raise ValidationError(where, f"expected an OP2 (USET or EQEXIN table) or a grid,component CSV, got {path.name!r}")
    bad = (m.comp < 0) | (m.comp > 6)
    if np.any(bad):
        k = int(np.flatnonzero(bad)[0])
        raise ValidationError(where, f"{m.source}: row {k + 1} has component {int(m.comp[k])}: expected 1-6 (0 for a scalar point)")
    key = m.grid * 10 + m.comp
    u, cnt = np.unique(key, return_counts=True)
    if np.any(cnt > 1):
        g = int(u[cnt > 1][0])
        raise ValidationError(where, f"{m.source}: grid {g // 10} component {g % 10} appears {int(cnt.max())} times")
    return m


def solid_translations(M: sp.csr_matrix, K: sp.csr_matrix, dmap: DofMap, ids: np.ndarray, where: str = "model.dofmap"):
    """M and K on the translations of the grids ``ids`` (ascending), x y z each, from matrices
    whose rows ``dmap`` names.

    Errors: a map whose size is not the matrices'; rows naming grids that are not in the bulk
    data; a bulk grid with a translation missing from the map (the matrices are then not those of
    the whole structure, e.g. an a-set with the clamp SPC'd: export the DoF the clamp holds too);
    mass or stiffness on the other rows (rotations, scalar points)."""
    if dmap.size != M.shape[0]:
        raise ValidationError(where, f"the DoF map ({dmap.source}) has {dmap.size} rows, the matrices are "
                                     f"{M.shape[0]} x {M.shape[1]}: they do not belong together")
    pos = {int(g): k for k, g in enumerate(ids)}
    on_grid = dmap.comp > 0
    unknown = sorted({int(g) for g in dmap.grid[on_grid] if int(g) not in pos})
    if unknown:
        raise ValidationError(where, f"{len(unknown)} grids of the DoF map ({dmap.source}) are not in the bulk data: "
                                     f"{unknown[:10]}")
    tr = on_grid & (dmap.comp <= 3)
    target = np.full(dmap.size, -1, dtype=np.int64)
    target[tr] = np.array([3 * pos[int(g)] + int(c) - 1 for g, c in zip(dmap.grid[tr], dmap.comp[tr])], dtype=np.int64)
    have = np.zeros(3 * ids.size, bool)
    have[target[tr]] = True
    if not have.all():
        miss = np.flatnonzero(~have)
        grids = sorted({int(ids[k // 3]) for k in miss})
        raise ValidationError(where, f"the DoF map ({dmap.source}) lacks {miss.size} translations of {len(grids)} bulk "
                                     f"grids (e.g. grid {grids[0]} component {miss[0] % 3 + 1}); grids: {grids[:10]}: "
                                     "the matrices must hold every translation of the free structure (the clamp is "
                                     "applied from the interface), e.g. the g-set or an a-set without SPCs on the solid grids")
    other = np.flatnonzero(~tr)
    if other.size:
        for name, A in (("mass", M), ("stiffness", K)):
            coo = A.tocoo()
            mark = np.zeros(dmap.size, bool)
            mark[other] = True
            hit = (mark[coo.row] | mark[coo.col]) & (coo.data != 0)
            if np.any(hit):
                r = int(coo.row[hit][0] if mark[coo.row[hit][0]] else coo.col[hit][0])
                raise ValidationError(where, f"the {name} matrix has entries on grid {int(dmap.grid[r])} component "
                                             f"{int(dmap.comp[r])} ({int(hit.sum())} entries): only the translations "
                                             "of solid grids may carry mass or stiffness")
    # permutation: new row target[k] <- old row k
    P = sp.csr_matrix((np.ones(int(tr.sum())), (target[tr], np.flatnonzero(tr))), shape=(3 * ids.size, dmap.size))
    return (P @ M @ P.T).tocsr(), (P @ K @ P.T).tocsr()
