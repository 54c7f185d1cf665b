"""Nastran readers on pyyeti (``pyyeti.nastran.bulk``, ``.op4``, ``.op2``); pyNastran is not used.

This module is the SOLID route (CTETRA models with 3-DoF grids in basic).  Every other Nastran
model (beams, shells, springs, rigid elements, lumped masses, local and curvilinear coordinate
systems, scalar points, single-grid interfaces, DMIG matrices) goes the matrix route:
:mod:`fem_models.io.gset` (bulk data), :mod:`fem_models.io.matrix_route` (frames, RBE2, SPC,
exact condensation) and :mod:`fem_models.io.gset_mesh` (the mesh), chosen by
:func:`fem_models.io.assemble.import_model`.  The refusals below are those of the solid reader.

* :func:`read_bulk` - GRID cards (with their CP coordinate systems), CTETRA (4 or 10 nodes) and
  MAT1 cards of a bulk-data file (8- or 16-character fixed field or free field, read by
  ``pyyeti.nastran.bulk.rdcards``/``rdgrids``);
* :func:`read_matrices` - the mass and stiffness matrices from an OP4 file (``pyyeti.nastran.op4``;
  large bigmat files through the vectorised :mod:`fem_models.io.op4`),
  with their DoF map: the Nastran g-set order (grids ascending by id, components 1-6 each) or the
  translational components only (1-3 each, e.g. an a-set of the solid grids' components 123);
* :func:`read_modes` - SOL 103 eigenvalues and eigenvectors from an OP2 file (OUGV1 table,
  ``pyyeti.nastran.op2.rdpostop2``), for the modal route.

Coordinate systems supported: grids located (CP) in the basic system 0 or in rectangular
``CORD2R`` systems (chained through their RID to other CORD2R or to 0); displacement systems (CD)
must be basic, since M and K are then in basic components.  Cylindrical or spherical systems
(``CORD1C/2C/1S/2S``), ``CORD1R`` (defined by grids) and CD != 0 are refused with a message naming
the card and the grid.

Solid models in Nastran have 6 DoF per grid in the g-set with the rotations of solid-only grids
carrying neither mass nor stiffness (they are removed by AUTOSPC).  The reader keeps the
translations and refuses a model whose rotational DoF carry mass or stiffness (beams, shells,
RBEs): these must be condensed to the translations of the solid grids first.
"""
from __future__ import annotations

import io
import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import scipy.sparse as sp

from masv.validation import ValidationError

from ._pyyeti import nastran

CTETRA_NODES = {4: "Tet4", 10: "Tet10"}     # Nastran CTETRA G1-G10 order = Abaqus C3D10 = Exudyn Tet10
_CORD_CARDS = r"CORD[123][RCS]"
_CORD_NAMES = [f"CORD{i}{t}" for i in "123" for t in "RCS"]
_OTHER_NAMES = ["CHEXA", "CPENTA", "CPYRAM", "CQUAD4", "CQUAD8", "CTRIA3", "CTRIA6", "CBAR", "CBEAM", "CROD",
                "CELAS1", "CELAS2", "CELAS3", "CELAS4", "CBUSH", "CONM2"]
_OTHER_CARDS = "(" + "|".join(_OTHER_NAMES) + ")"


@dataclass(frozen=True)
class BulkModel:
    """Grids (ids ascending, basic coordinates in model units), solid elements and materials."""

    ids: np.ndarray                 # (n,) int, ascending
    xyz: np.ndarray                 # (n, 3) basic coordinates, model length unit
    elements: dict                  # "Tet4"/"Tet10" -> (ne, k) grid ids
    materials: dict                 # MAT1 id -> (E, nu, rho), model units
    coords: dict = field(default_factory=dict)   # CORD2R id -> (origin (3,), T (3, 3) local -> basic)


def _exists(path: Path, field_name: str) -> Path:
    path = Path(path)
    if not path.is_file():
        raise ValidationError(field_name, f"file not found: {path}")
    return path


def _cord2r_systems(cards: list, where: str) -> dict:
    """Origin and local-to-basic rotation of every CORD2R (chained RIDs resolved)."""
    raw = {}
    for c in cards:
        name, cid = c[0], int(c[1])
        if name != "CORD2R":
            kind = {"C": "cylindrical", "S": "spherical", "R": "rectangular, defined by grids"}[name[-1]]
            raw[cid] = name + f" ({kind})"
            continue
        vals = [0.0 if v == "" or v is None else float(v) for v in c[2:12]]
        vals += [0.0] * (10 - len(vals))
        raw[cid] = (int(vals[0]), np.array(vals[1:4]), np.array(vals[4:7]), np.array(vals[7:10]))
    out = {0: (np.zeros(3), np.eye(3))}

    def resolve(cid, chain=()):
        if cid in out:
            return out[cid]
        if cid not in raw:
            raise ValidationError(where, f"coordinate system {cid} is not defined in the bulk data")
        if isinstance(raw[cid], str):
            raise ValidationError(where, f"coordinate system {cid} is {raw[cid]}: not supported; supported: "
                                         "basic (0) and CORD2R")
        if cid in chain:
            raise ValidationError(where, f"coordinate systems {list(chain)} reference each other in a loop")
        rid, A, B, C = raw[cid]
        o_r, T_r = resolve(rid, chain + (cid,))
        z = B - A
        if np.linalg.norm(z) == 0:
            raise ValidationError(where, f"CORD2R {cid}: points A and B coincide")
        z = z / np.linalg.norm(z)
        y = np.cross(z, C - A)
        if np.linalg.norm(y) == 0:
            raise ValidationError(where, f"CORD2R {cid}: point C lies on the z axis")
        y = y / np.linalg.norm(y)
        x = np.cross(y, z)
        T_loc = np.column_stack([x, y, z])        # local -> reference system
        out[cid] = (o_r + T_r @ A, T_r @ T_loc)
        return out[cid]

    for cid in raw:
        if not isinstance(raw[cid], str):
            resolve(cid)
    return out, raw, resolve


_CARD_NAME = re.compile(r"([A-Za-z][A-Za-z0-9]*)")


def split_cards(text: str) -> dict | None:
    """Bulk-data text grouped by card name (continuation lines kept with their card), so that
    each pyyeti ``rdcards`` pass reads only its own cards; ``None`` if the file has INCLUDE
    statements (then pyyeti reads the whole file and follows them)."""
    groups: dict = {}
    current = None
    for line in text.splitlines(True):
        if not line.strip() or line.startswith("$"):
            continue
        head = line[:1]
        if head in "+*, \t":                     # continuation (or blank first field)
            if current is not None:
                current.append(line)
            continue
        m = _CARD_NAME.match(line)
        name = m.group(1).upper() if m else ""
        if name == "INCLUDE":
            return None
        current = groups.setdefault(name, [])
        current.append(line)
    return {k: "".join(v) for k, v in groups.items()}


def read_bulk(path) -> BulkModel:
    """Read GRID, CORD2R, CTETRA and MAT1 cards of a Nastran bulk-data file (module docstring)."""
    bulk, _, _ = nastran()

    path = _exists(path, "model.bulk")
    where = f"{path}"
    groups = split_cards(path.read_text(encoding="utf-8", errors="replace"))

    def src(*names):
        """A file-like of the named cards only (the whole file when it has INCLUDEs)."""
        if groups is None:
            return str(path)
        return io.StringIO("".join(groups.get(n, "") for n in names))

    grids = bulk.rdgrids(src("GRID"))
    if grids is None or len(grids) == 0:
        raise ValidationError(f"{where}:GRID", "no GRID cards found")
    grids = np.atleast_2d(grids)
    ids = grids[:, 0].astype(np.int64)
    if np.unique(ids).size != ids.size:
        u, c = np.unique(ids, return_counts=True)
        dup = u[c > 1]
        raise ValidationError(f"{where}:GRID", f"duplicate grid ids {dup[:10].tolist()}")
    cd = grids[:, 5].astype(np.int64)
    if np.any(cd != 0):
        i = int(np.flatnonzero(cd != 0)[0])
        raise ValidationError(f"{where}:GRID {ids[i]}",
                              f"displacement coordinate system CD = {cd[i]} is not supported (M and K would be in "
                              f"local components); supported: CD = 0 (basic) on every grid")
    cords = bulk.rdcards(src(*_CORD_NAMES), _CORD_CARDS, regex=True, keep_name=True, return_var="list") or []
    systems, raw, resolve = _cord2r_systems(cords, f"{where}:CORD")
    xyz = grids[:, 2:5].astype(float).copy()
    for cp in np.unique(grids[:, 1].astype(np.int64)):
        if cp == 0:
            continue
        sel = grids[:, 1].astype(np.int64) == cp
        try:
            o, T = resolve(int(cp))
        except ValidationError as exc:
            raise ValidationError(f"{where}:GRID {ids[sel][0]}", exc.message) from None
        xyz[sel] = o + xyz[sel] @ T.T
    order = np.argsort(ids)
    ids, xyz = ids[order], xyz[order]

    elements = {}
    tets = bulk.rdcards(src("CTETRA"), "CTETRA", blank=0, dtype=np.int64)
    if tets is not None and len(tets):
        tets = np.atleast_2d(tets)
        nodes = tets[:, 2:]
        counts = (nodes != 0).sum(axis=1)
        for k in np.unique(counts):
            if k not in CTETRA_NODES:
                raise ValidationError(f"{where}:CTETRA {int(tets[counts == k][0, 0])}",
                                      f"expected 4 or 10 grids, got {k}")
            elements[CTETRA_NODES[k]] = nodes[counts == k][:, :k]
    other = bulk.rdcards(src(*_OTHER_NAMES), _OTHER_CARDS, regex=True, keep_name=True, return_var="list") or []
    if other:
        names = sorted({c[0] for c in other})
        raise ValidationError(f"{where}:elements", f"unsupported element cards {names}: the importer takes solid "
                                                   "CTETRA models (4 or 10 grids) with 3-DoF grids only")
    materials = {}
    mats = bulk.rdcards(src("MAT1"), "MAT1", blank=np.nan)
    if mats is not None and len(mats):
        for row in np.atleast_2d(mats):
            mid, E, G, nu = int(row[0]), row[1], row[2], row[3]
            rho = row[4] if row.size > 4 else np.nan
            if np.isnan(nu) and not np.isnan(E) and not np.isnan(G):
                nu = E / (2 * G) - 1.0                       # MAT1: G = E / (2 (1 + nu))
            materials[mid] = (float(E), float(nu), float(rho))
    return BulkModel(ids, xyz, elements, materials,
                     {k: v for k, v in systems.items() if k != 0})


def read_matrices(path, mass: str = "mgg", stiffness: str = "kgg") -> tuple:
    """The named mass and stiffness matrices of an OP4 file (scipy CSR, model units).

    Bigmat binary real double files go through :mod:`fem_models.io.op4` (vectorised), any other
    OP4 layout through ``pyyeti.nastran.op4.read``."""
    from . import op4

    path = _exists(path, "model.matrices")
    try:
        mats = op4.read(path)
    except Exception as exc:                                 # pyyeti raises bare exceptions on bad files
        raise ValidationError(f"{path}", f"not a readable OP4 file ({type(exc).__name__}: {exc}); DMIG matrices are "
                                         "read from a bulk-data file (any suffix but .op4)") from exc
    out = []
    for key, name in (("mass", mass), ("stiffness", stiffness)):
        if name.lower() not in mats:
            raise ValidationError(f"model.{key}", f"no matrix {name!r} in {path}; it holds "
                                                  f"{sorted(k.upper() for k in mats)}")
        A = mats[name.lower()]
        A = sp.csr_matrix(A, dtype=float)
        if A.shape[0] != A.shape[1]:
            raise ValidationError(f"model.{key}", f"{name} is {A.shape[0]} x {A.shape[1]}, expected a square matrix")
        out.append(A)
    if out[0].shape != out[1].shape:
        raise ValidationError("model", f"{mass} is {out[0].shape} but {stiffness} is {out[1].shape}")
    return tuple(out)


def translational_dofs(ids: np.ndarray, M: sp.csr_matrix, K: sp.csr_matrix, where: str = "model.matrices"):
    """Map g-set (6 per grid) or translational (3 per grid) matrices to 3 DoF per grid.

    Returns ``(M3, K3, dof_map)``: the (3n x 3n) matrices in the order ``x, y, z`` per grid (ids
    ascending) and the name of the map used.  g-set rotations must carry no mass and no stiffness.
    """
    n = ids.size
    size = M.shape[0]
    if size == 3 * n:
        return M, K, "translational (components 1-3 of each grid, ids ascending)"
    if size != 6 * n:
        raise ValidationError(where, f"the DoF map does not match the matrices: they are {size} x {size}, the bulk data "
                                     f"has {n} grids (expected {6 * n} for the g-set, 6 per grid, or {3 * n} for "
                                     f"the translations, 3 per grid)")
    rot = np.zeros(size, bool)
    for c in (3, 4, 5):
        rot[c::6] = True
    for name, A in (("mass", M), ("stiffness", K)):
        coo = A.tocoo()
        hit = (rot[coo.row] | rot[coo.col]) & (coo.data != 0)
        if np.any(hit):
            k = int(coo.row[hit][0] if rot[coo.row[hit][0]] else coo.col[hit][0])
            raise ValidationError(where, f"the {name} matrix has entries on rotational DoF (grid {int(ids[k // 6])} "
                                         f"component {k % 6 + 1}, {int(hit.sum())} entries): only 3-DoF solid models "
                                         "are supported; condense the rotations (or the beams/shells/RBEs that carry "
                                         "them) onto the solid grids' translations first")
    keep = np.flatnonzero(~rot)
    return M[keep][:, keep].tocsr(), K[keep][:, keep].tocsr(), "g-set (6 per grid, ids ascending; rotations empty, dropped)"


@dataclass(frozen=True)
class NastranModes:
    """SOL 103 real modes from OP2: eigenvalues ``lam`` (omega^2, rad^2/s^2) and shapes ``phi``
    (ndof x k, model units, mass-normalised as Nastran wrote them) at ``dof`` (ndof x 2: grid id,
    component 1-6)."""

    lam: np.ndarray
    phi: np.ndarray
    dof: np.ndarray

    @property
    def frequencies_hz(self) -> np.ndarray:
        return np.sqrt(np.abs(self.lam)) / (2 * np.pi)


def read_modes(path) -> NastranModes:
    """Eigenvalues and eigenvectors of the first OUGV1 (SOL 103) table of an OP2 file."""
    _, op2, _ = nastran()

    path = _exists(path, "model.modes")
    try:
        post = op2.rdpostop2(str(path), getougv1=True)
    except Exception as exc:
        raise ValidationError(f"{path}", f"not a readable OP2 file ({exc})") from exc
    tabs = post.get("mats", {}).get("ougv1") or []
    if not tabs:
        raise ValidationError(f"{path}", "no OUGV1 (eigenvector) table: write it with DISP(PLOT) = ALL and PARAM,POST,-1 in SOL 103")
    t = tabs[0]
    lam = np.asarray(t["lambda"], float).ravel()
    phi = np.asarray(t["ougv1"], float)
    dof = np.asarray(t["dof"]).astype(np.int64)
    if phi.shape != (dof.shape[0], lam.size):
        raise ValidationError(f"{path}", f"OUGV1 shapes do not agree: phi {phi.shape}, {dof.shape[0]} DoF, {lam.size} eigenvalues")
    return NastranModes(lam, phi, dof)


def modes_on_grids(modes: NastranModes, ids: np.ndarray, units) -> tuple:
    """SOL 103 modes in SI on the translations of the grids ``ids`` (ascending, the mesh order).

    Returns ``(omega (k,) rad/s, Phi (3n, k))`` with ``Phi_SI = Phi / sqrt(f_m)`` (mass-normalised
    shapes carry 1/sqrt(mass); lengths cancel, :mod:`fem_models.io.units`) and the eigenvalues
    unchanged (time in s).  Grids of ``ids`` missing from the OP2 DoF list, or rotational
    components with non-zero shapes (a model that is not 3-DoF solid), are errors."""
    from .units import unit_system
    u = units if not isinstance(units, str) else unit_system(units)
    pos = {int(g): k for k, g in enumerate(ids)}
    grid, comp = modes.dof[:, 0], modes.dof[:, 1]
    rot = comp > 3
    if np.any(rot) and np.any(modes.phi[rot] != 0):
        g = int(grid[rot][np.flatnonzero(np.any(modes.phi[rot] != 0, axis=1))[0]])
        raise ValidationError("model.modes", f"the eigenvectors rotate grid {g}: only 3-DoF solid models are supported")
    tr = ~rot
    missing = sorted(set(int(x) for x in ids) - set(int(x) for x in grid[tr]))
    if missing:
        raise ValidationError("model.modes", f"{len(missing)} grids of the model have no eigenvector rows in the OP2 "
                                             f"(write DISP(PLOT) = ALL): {missing[:10]}")
    Phi = np.zeros((3 * len(ids), modes.lam.size))
    rows = np.array([3 * pos[int(g)] + int(c) - 1 for g, c in zip(grid[tr], comp[tr]) if int(g) in pos])
    sel = np.array([int(g) in pos for g in grid[tr]])
    Phi[rows] = modes.phi[tr][sel]
    omega = np.sqrt(np.clip(modes.lam, 0.0, None))
    return omega, Phi / np.sqrt(u.f_m)
