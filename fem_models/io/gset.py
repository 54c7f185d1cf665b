"""The g-set of a Nastran model from its bulk data: grids, scalar points, coordinate systems,
rigid elements and single-point constraints, for matrices of ANY element set (the matrix route).

What is read (everything else in the bulk data is left to the matrices, which already hold it):

* ``GRID`` (CP and CD), ``SPOINT``; coordinate systems ``CORD2R``, ``CORD2C``, ``CORD2S`` (nested
  through RID, read by ``pyyeti.nastran.bulk.bulk2uset``) and ``CORD1R``, ``CORD1C``, ``CORD1S``
  (defined by three grids; turned into the equivalent ``CORD2`` once their grids are located);
* ``RBE2`` (applied here: MYSTRAN, like Nastran's ``OUTPUT4 KGG``, writes the g-set matrices
  BEFORE the multipoint constraints, so the matrices must be the g-set and the RBE2s are not in
  them; this is checked: the sizes must be those of the g-set);
* ``SPC1`` and ``SPC`` (zero enforced values) of the set the case control selects (``SPC = n``
  when the file has a case control, else the only set in the file);
* element cards are counted for the provenance and drawn (``CQUAD4``, ``CTRIA3`` as shells,
  ``CBAR``/``CBEAM``/``CROD`` as lines); their stiffness and mass come from the matrices.

The g-set order is Nastran's: grids and scalar points together by id ascending, 6 components per
grid, 1 per scalar point; the matrices are in each grid's CD frame (``OUTPUT4 KGG``, ``MGG``).
:func:`to_basic` turns them to basic components with the frame of each grid evaluated at the
grid (cylindrical and spherical frames depend on the location).  :func:`rbe2_map` builds the
rigid-element map ``u_g = G u_n`` in basic components.
"""
from __future__ import annotations

import dataclasses
import io
import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import scipy.sparse as sp

from masv.validation import ValidationError

from ._pyyeti import nastran
from .nastran import split_cards

_CORD2 = ("CORD2R", "CORD2C", "CORD2S")
_CORD1 = ("CORD1R", "CORD1C", "CORD1S")
#: Element cards drawn in the mesh (their matrices are in KGG/MGG): name -> mesh element type
DRAWN = {"CQUAD4": "Quad4", "CTRIA3": "Tri3", "CBAR": "Bar2", "CBEAM": "Bar2", "CROD": "Bar2"}
#: Rigid and multipoint cards other than RBE2 the g-set route refuses (named in the message)
REFUSED = ("RBE3", "RBAR", "RBAR1", "RBE1", "RROD", "RSPLINE", "MPC", "MPCADD", "SPCADD", "SPCD", "SUPORT")


@dataclass(frozen=True)
class GsetBulk:
    """The bulk data of a matrix-route model (module docstring); lengths in model units."""

    ids: np.ndarray            # (n,) grid ids ascending
    xyz: np.ndarray            # (n, 3) basic coordinates
    T: np.ndarray              # (n, 3, 3) CD frame at the grid -> basic (columns: local axes)
    cd: np.ndarray             # (n,) CD ids
    spoints: np.ndarray        # (s,) scalar point ids ascending
    rbe2: tuple                # (eid, independent grid, components "123456", dependent grids)
    spc: dict                  # grid/spoint id -> components string held to zero
    elements: dict             # mesh element type -> (ne, k) grid ids
    cards: dict                # card name -> count
    source: str = ""
    dof: np.ndarray = field(default=None)     # (N, 2) g-set rows: id, component (0: scalar point)
    input_seq: tuple = ()                     # (id, 1 grid / 0 scalar point) in the order of the cards
    order: str = "ascending"                  # g-set order of ``dof``: "ascending" or "input"

    @property
    def size(self) -> int:
        return int(self.dof.shape[0])


def _src(groups, path, *names):
    if groups is None:
        return str(path)
    return io.StringIO("".join(groups.get(n, "") for n in names))


def _case_spc(text: str) -> int | None:
    """The ``SPC = n`` of the case control, if the file has one (before BEGIN BULK)."""
    head = re.split(r"^\s*BEGIN\s+BULK", text, maxsplit=1, flags=re.I | re.M)[0] if "CEND" in text.upper() else ""
    m = re.search(r"^\s*SPC\s*=\s*(\d+)", head, flags=re.I | re.M)
    return int(m.group(1)) if m else None


def _cord1_as_cord2(groups, path, grids: np.ndarray, where: str) -> str:
    """CORD1R/C/S cards as the equivalent CORD2 text (origin, z-axis point, x-z plane point in
    basic).  Their three grids must be located in basic or in CORD2 systems."""
    bulk, _, _ = nastran()
    cards = []
    for name in _CORD1:
        for c in bulk.rdcards(_src(groups, path, name), name, keep_name=True, return_var="list") or []:
            vals = [int(v) for v in c[1:] if v not in ("", None)]
            for k in range(0, len(vals) - 3, 4):
                cards.append((name, *vals[k:k + 4]))
    if not cards:
        return ""
    cord1 = {c[1] for c in cards}
    ok = ~np.isin(grids[:, 1], list(cord1))
    text = "".join(f"GRID,{int(g[0])},{int(g[1])},{float(g[2])!r},{float(g[3])!r},{float(g[4])!r}\n" for g in grids[ok])
    u, _ = _uset(text + "".join(groups.get(n, "") for n in _CORD2), where)
    loc = {int(i): u.loc[(i, 1), ["x", "y", "z"]].to_numpy(float) for i in u.index.get_level_values(0).unique()}
    out = ""
    for name, cid, *g in cards:
        if not all(x in loc for x in g):
            raise ValidationError(f"{where}:{name} {cid}", f"its grids {g} are not all in the bulk data located in "
                                                           "basic or a CORD2 system; supported: CORD1 systems defined "
                                                           "by such grids")
        a, b, c = (loc[x] for x in g)
        out += (f"CORD2{name[-1]},{cid},0," + ",".join(repr(float(x)) for x in (*a, *b)) + "\n,"
                + ",".join(repr(float(x)) for x in c) + "\n")
    return out


def _uset(text: str, where: str):
    bulk, _, _ = nastran()
    try:
        return bulk.bulk2uset(io.StringIO(text))
    except Exception as exc:               # pyyeti raises bare KeyErrors on undefined systems
        raise ValidationError(f"{where}:GRID", f"a grid names a coordinate system (CP or CD) that is not defined "
                                               f"in the bulk data ({type(exc).__name__}: {exc})") from None


def frame_at(coord: np.ndarray, x: np.ndarray) -> np.ndarray:
    """Local axes (columns, in basic) of the coordinate system ``coord`` (pyyeti's 5 x 3 ``[id
    type 0; origin; T]``) at the basic point ``x``: rectangular T, cylindrical (r, theta, z) or
    spherical (r, theta from z, phi about z) unit vectors there."""
    kind, o, T = int(coord[0, 1]), coord[1], coord[2:]
    if kind == 1:
        return T
    p = T.T @ (x - o)
    phi = np.arctan2(p[1], p[0]) if np.hypot(p[0], p[1]) > 0 else 0.0
    c, s = np.cos(phi), np.sin(phi)
    if kind == 2:
        L = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    else:
        th = np.arctan2(np.hypot(p[0], p[1]), p[2])
        ct, st = np.cos(th), np.sin(th)
        L = np.array([[st * c, ct * c, -s], [st * s, ct * s, c], [ct, -st, 0.0]])
    return T @ L


def _cards(groups, name: str, where: str) -> list:
    bulk, _, _ = nastran()
    return bulk.rdcards(io.StringIO(groups.get(name, "")), name, keep_name=True, return_var="list") or []


def _ints(card, start: int) -> list:
    """Integer fields of a card from ``start`` (blanks dropped; THRU ranges expanded)."""
    vals = [v for v in card[start:] if v not in ("", None)]
    out, k = [], 0
    while k < len(vals):
        v = vals[k]
        if isinstance(v, str) and v.strip().upper() == "THRU" and out and k + 1 < len(vals):
            out.extend(range(out[-1] + 1, int(vals[k + 1]) + 1))
            k += 2
            continue
        out.append(int(v))
        k += 1
    return out


def read_gset_bulk(path) -> GsetBulk:
    """Read the g-set description of a bulk-data file (module docstring)."""
    bulk, _, _ = nastran()
    path = Path(path)
    if not path.is_file():
        raise ValidationError("model.bulk", f"file not found: {path}")
    where = str(path)
    text = path.read_text(encoding="utf-8", errors="replace")
    parts = re.split(r"^\s*BEGIN\s+BULK.*$", text, maxsplit=1, flags=re.I | re.M)
    groups = split_cards(parts[-1])
    if groups is None:
        raise ValidationError(f"{where}:INCLUDE", "the matrix route reads one bulk-data file: merge the INCLUDEd files")
    refused = sorted(n for n in REFUSED if n in groups)
    if refused:
        raise ValidationError(f"{where}:{refused[0]}", f"cards {refused} are not supported; supported rigid elements and "
                                                       "constraints: RBE2, SPC1 and SPC (zero values); apply the others "
                                                       "in the matrices (give the n-set) or replace them by RBE2")
    grids = bulk.rdgrids(_src(groups, path, "GRID"))
    if grids is None or len(grids) == 0:
        raise ValidationError(f"{where}:GRID", "no GRID cards found")
    grids = np.atleast_2d(grids)
    ids = grids[:, 0].astype(np.int64)
    u, dup = np.unique(ids, return_counts=True)
    if np.any(dup > 1):
        raise ValidationError(f"{where}:GRID", f"duplicate grid ids {u[dup > 1][:10].tolist()}")
    extra = _cord1_as_cord2(groups, path, grids, where)
    uset, coords = _uset(groups.get("GRID", "") + "".join(groups.get(n, "") for n in _CORD2) + extra, where)
    gid = uset.index.get_level_values(0).to_numpy()[::6].astype(np.int64)
    xyz = uset["x y z".split()].to_numpy(float).reshape(-1, 6, 3)[:, 0]
    cd = uset["x"].to_numpy().reshape(-1, 6)[:, 1].astype(np.int64)
    order = np.argsort(gid)
    gid, xyz, cd = gid[order], xyz[order], cd[order]
    T = np.array([frame_at(coords[int(c)], x) for c, x in zip(cd, xyz)]).reshape(-1, 3, 3)
    sp_ids = bulk.rdspoints(_src(groups, path, "SPOINT"))
    sp_ids = np.unique(np.asarray(sp_ids if sp_ids is not None else [], dtype=np.int64))
    clash = np.intersect1d(sp_ids, gid)
    if clash.size:
        raise ValidationError(f"{where}:SPOINT {int(clash[0])}", "a scalar point has the id of a grid")
    rbe2 = tuple((int(c[1]), int(c[2]), str(int(c[3])), tuple(_ints(c, 4))) for c in _cards(groups, "RBE2", where))
    spc = _spcs(groups, text, where)
    elements = {}
    for name, typ in DRAWN.items():
        k = {"Quad4": 4, "Tri3": 3, "Bar2": 2}[typ]
        conn = [_ints(c, 3)[:k] for c in _cards(groups, name, where)]
        if conn:
            elements.setdefault(typ, []).extend(conn)
    elements = {t: np.array(c, dtype=np.int64) for t, c in elements.items()}
    cards = {n: sum(1 for ln in v.splitlines() if ln[:1] not in "+*, \t") for n, v in groups.items()}
    comps = np.concatenate([np.tile(np.arange(1, 7), gid.size), np.zeros(sp_ids.size, np.int64)])
    rows = np.concatenate([np.repeat(gid, 6), sp_ids])
    o = np.lexsort((comps, rows))
    return GsetBulk(gid, xyz, T, cd, sp_ids, rbe2, spc, elements, cards, where,
                    np.column_stack([rows[o], comps[o]]), tuple(_input_sequence(parts[-1])))


def _input_sequence(text: str) -> list:
    """Grid and scalar point ids in the order of their GRID and SPOINT cards in the bulk text
    (free or fixed field; SPOINT ranges with THRU expanded)."""
    seq = []
    for line in text.splitlines():
        head = line[:8].split(",")[0].strip().upper().rstrip("*")
        if head not in ("GRID", "SPOINT"):
            continue
        f = [x.strip() for x in line.split(",")] if "," in line else \
            [line[k:k + 8].strip() for k in range(0, min(len(line), 72), 8)]
        if head == "GRID":
            seq.append((int(f[1]), 1))
            continue
        vals, k = f[1:9], 0
        while k < len(vals):
            v = vals[k]
            if v.upper() == "THRU" and seq and k + 1 < len(vals):
                seq.extend((i, 0) for i in range(seq[-1][0] + 1, int(vals[k + 1]) + 1))
                k += 2
                continue
            if v:
                seq.append((int(v), 0))
            k += 1
    return seq


def in_input_order(model: GsetBulk) -> GsetBulk:
    """The same model with the g-set in the order of the GRID and SPOINT cards (MYSTRAN's
    KGG/MGG order; Nastran sorts by id)."""
    rows, comps = [], []
    for i, kind in model.input_seq:
        rows += [i] * (6 if kind else 1)
        comps += list(range(1, 7)) if kind else [0]
    return dataclasses.replace(model, dof=np.column_stack([rows, comps]).astype(np.int64), order="input")


def _spcs(groups, text: str, where: str) -> dict:
    """{id: components} of the selected SPC set (SPC1 and SPC with zero values)."""
    sets = {}
    for c in _cards(groups, "SPC1", where):
        sid, comp = int(c[1]), str(int(c[2]))
        for g in _ints(c, 3):
            sets.setdefault(sid, {}).setdefault(g, set()).update(comp)
    for c in _cards(groups, "SPC", where):
        sid = int(c[1])
        f = list(c[2:]) + [""] * 6
        for g, comp, val in ((f[0], f[1], f[2]), (f[3], f[4], f[5])):
            if g in ("", None):
                continue
            if val not in ("", None) and float(val) != 0.0:
                raise ValidationError(f"{where}:SPC {sid}", f"grid {int(g)}: enforced value {val}: supported: zero "
                                                            "values only (SPCD is not read)")
            sets.setdefault(sid, {}).setdefault(int(g), set()).update(str(int(comp or 0)))
    if not sets:
        return {}
    chosen = _case_spc(text)
    if chosen is None:
        if len(sets) > 1:
            raise ValidationError(f"{where}:SPC1", f"SPC sets {sorted(sets)} and no case control SPC = n selecting one")
        chosen = next(iter(sets))
    if chosen not in sets:
        raise ValidationError(f"{where}:SPC1", f"the case control selects SPC = {chosen}, the bulk data has sets {sorted(sets)}")
    return {g: "".join(sorted(c)) for g, c in sets[chosen].items()}


def to_basic(A: sp.spmatrix, model: GsetBulk) -> sp.csr_matrix:
    """A g-set matrix in the grids' CD frames -> basic components (``T A T^T``, T block-diagonal)."""
    rows = np.flatnonzero(model.dof[:, 1] > 0).reshape(-1, 6)          # each grid's 6 rows
    pos = {int(g): k for k, g in enumerate(model.ids)}
    T = model.T[[pos[int(g)] for g in model.dof[rows[:, 0], 0]]]
    blocks = np.zeros((model.ids.size, 6, 6))
    blocks[:, :3, :3] = T
    blocks[:, 3:, 3:] = T
    r = np.repeat(rows, 6, axis=1).ravel()
    c = np.tile(rows, (1, 6)).ravel()
    Tg = sp.csr_matrix((blocks.reshape(-1, 36).ravel(), (r, c)), shape=(model.size, model.size))
    sps = np.flatnonzero(model.dof[:, 1] == 0)
    Tg = Tg + sp.csr_matrix((np.ones(sps.size), (sps, sps)), shape=Tg.shape)
    return (Tg @ sp.csr_matrix(A) @ Tg.T).tocsr()


def rbe2_map(model: GsetBulk, where: str = "model.bulk") -> tuple:
    """``(G, keep)``: the RBE2 map ``u_g = G u_n`` in basic components (G: g x n sparse) and the
    g-set rows of the n-set.  Dependent components: all of 123456, or a subset on a grid whose CD
    is basic that takes the translations all or none (a 3-DoF mesh node cannot keep part of them);
    chains (an independent grid that is another RBE2's dependent) are resolved."""
    row = {(int(g), int(c)): k for k, (g, c) in enumerate(model.dof)}
    pos = {int(g): k for k, g in enumerate(model.ids)}
    dep = {}                                     # g-set row -> {g-set row: coefficient}
    for eid, gi, cm, deps in model.rbe2:
        w = f"{where}:RBE2 {eid}"
        comps = sorted({int(c) for c in cm})
        if gi not in pos:
            raise ValidationError(w, f"independent grid {gi} is not a GRID of the bulk data (scalar points are not supported)")
        if not set(comps) <= {1, 2, 3, 4, 5, 6} or (0 < len(set(comps) & {1, 2, 3}) < 3):
            raise ValidationError(w, f"CM = {cm}: supported: components 123456, 456, or 123 with any of 456")
        for d in deps:
            if d not in pos:
                raise ValidationError(w, f"dependent grid {d} is not a GRID of the bulk data")
            if len(comps) < 6 and model.cd[pos[d]] != 0:
                raise ValidationError(w, f"CM = {cm} on dependent grid {d} whose CD = {model.cd[pos[d]]}: partial "
                                         "components are supported on grids displaced in basic (CD = 0) only")
            arm = model.xyz[pos[d]] - model.xyz[pos[gi]]
            R = np.eye(6)
            R[:3, 3:] = -np.array([[0, -arm[2], arm[1]], [arm[2], 0, -arm[0]], [-arm[1], arm[0], 0]])
            for c in comps:
                r = row[(d, c)]
                if r in dep:
                    raise ValidationError(w, f"grid {d} component {c} is already a dependent of another RBE2")
                dep[r] = {row[(gi, j + 1)]: R[c - 1, j] for j in range(6) if R[c - 1, j] != 0.0}
    for _ in range(len(dep) + 1):                # resolve chains
        changed = False
        for r, terms in dep.items():
            if any(k in dep for k in terms):
                new = {}
                for k, v in terms.items():
                    for k2, v2 in (dep[k].items() if k in dep else ((k, 1.0),)):
                        new[k2] = new.get(k2, 0.0) + v * v2
                dep[r] = new
                changed = True
        if not changed:
            break
    else:
        raise ValidationError(f"{where}:RBE2", "the RBE2 elements depend on each other in a loop")
    keep = np.array([k for k in range(model.size) if k not in dep], dtype=np.int64)
    col = {k: j for j, k in enumerate(keep)}
    rr = list(keep) + [r for r in dep for _ in dep[r]]
    cc = list(range(keep.size)) + [col[k] for r in dep for k in dep[r]]
    vv = [1.0] * keep.size + [v for r in dep for v in dep[r].values()]
    return sp.csr_matrix((vv, (rr, cc)), shape=(model.size, keep.size)), keep


def rigid_motions(model: GsetBulk) -> np.ndarray:
    """(N, 6) rigid translations and rotations (about the grids' mean) of the g-set rows in basic
    components; scalar points do not move."""
    pos = {int(g): k for k, g in enumerate(model.ids)}
    R = np.zeros((model.size, 6))
    on = np.flatnonzero(model.dof[:, 1] > 0)
    g = np.array([pos[int(i)] for i in model.dof[on, 0]], dtype=np.int64)
    c = model.dof[on, 1] - 1
    d = model.xyz[g] - model.xyz.mean(axis=0)
    tr = c < 3
    R[on[tr], c[tr]] = 1.0
    for j in range(3):                                # rotation j: e_j x d on the translations
        e = np.zeros(3)
        e[j] = 1.0
        R[on[tr], 3 + j] = np.cross(e, d[tr])[np.arange(tr.sum()), c[tr]]
    R[on[~tr], c[~tr]] = 1.0                          # rotation rows: theta itself (columns 3-5)
    return R

