"""Abaqus readers: the input-file mesh and the ``*MATRIX GENERATE`` mass/stiffness exports.

Input file (:func:`read_input`): ``*NODE`` (label, x, y, z), ``*ELEMENT, TYPE=C3D4|C3D10`` (also
the C3D10 variants H/M/MH/HS, the same nodes), ``*NSET`` and ``*ELSET`` (lists of labels or
``GENERATE`` first, last, step; ``*NSET, ELSET=...`` takes the nodes of an element set), ``*MATERIAL``
with ``*ELASTIC`` (E, nu) and ``*DENSITY``.  Keywords and parameters are case-insensitive, ``**``
lines are comments.  Parts/instances/assemblies are not flattened: a model with more than one
``*PART`` or any ``*INSTANCE`` with a translation is refused (export the flat "input file" model).

Exudyn's ``FEMinterface.ImportFromAbaqusInputFile`` was checked and does NOT fit as the reader: it
needs a ``*Part`` line followed directly by ``*Node``, ignores the node labels (it assumes them
1..n in order), reads only the first ``*Element`` block and no node or element sets.  The tests
use it as an independent cross-check on a single-part file with sequential labels.

Matrices (:func:`read_matrix`): ``*MATRIX OUTPUT, STIFFNESS, MASS, FORMAT=COORDINATE`` writes
``row column value`` lines (1-based global equation numbers).  For the 3-column whitespace form
the reader is Exudyn's ``FEMinterface.ReadMassMatrixFromAbaqus`` / ``ReadStiffnessMatrixFromAbaqus``
(``numpy.loadtxt``, 1-based -> 0-based, ``csr_matrix`` of the triplets, duplicates summed).  The
``FORMAT=MATRIX INPUT`` form ``node, dof, node, dof, value`` (comma separated) is read here.
Abaqus writes symmetric matrices as one triangle: a matrix with entries in one triangle only is
mirrored (``A + A^T - diag A``); one with both triangles must be symmetric (checked later).
Equation numbering of the COORDINATE form: equation ``3 k + c`` (0-based) is component ``c`` of
the k-th node in ascending label order: every node must carry exactly the DoFs 1-3 (solid
elements only, no constraints applied in the matrix step).
"""
from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import scipy.sparse as sp

from masv.validation import ValidationError

ELEMENT_TYPES = {"C3D4": "Tet4", "C3D10": "Tet10", "C3D10H": "Tet10", "C3D10M": "Tet10",
                 "C3D10MH": "Tet10", "C3D10HS": "Tet10"}
NODES = {"Tet4": 4, "Tet10": 10}


@dataclass(frozen=True)
class AbaqusModel:
    """Nodes (labels ascending, model units), solid elements (node labels), node/element sets."""

    ids: np.ndarray
    xyz: np.ndarray
    elements: dict          # "Tet4"/"Tet10" -> (ne, k) node labels
    nsets: dict             # NAME (upper case) -> (k,) node labels
    elsets: dict            # NAME -> (k,) element labels
    material: tuple | None  # (E, nu, rho) model units, or None


def _params(line: str) -> tuple[str, dict]:
    parts = [p.strip() for p in line[1:].split(",")]
    kw = parts[0].upper()
    params = {}
    for p in parts[1:]:
        if not p:
            continue
        k, _, v = p.partition("=")
        params[k.strip().upper()] = v.strip()
    return kw, params


def _ints(where: str, fields: list) -> list:
    try:
        return [int(f) for f in fields if f.strip()]
    except ValueError:
        raise ValidationError(where, f"expected integer labels, got {fields}") from None


def _generate(where: str, vals: list) -> list:
    if len(vals) not in (2, 3):
        raise ValidationError(where, f"GENERATE expects 'first, last[, step]', got {vals}")
    a, b, s = vals[0], vals[1], vals[2] if len(vals) == 3 else 1
    if s <= 0 or b < a:
        raise ValidationError(where, f"GENERATE expects first <= last and step > 0, got {vals}")
    return list(range(a, b + 1, s))


def read_input(path) -> AbaqusModel:
    """Parse an Abaqus input file (module docstring); errors name the file and the line."""
    path = Path(path)
    if not path.is_file():
        raise ValidationError("model.input", f"file not found: {path}")
    lines = path.read_text(encoding="utf-8", errors="replace").splitlines()
    nodes, elements, el_ids, nsets, elsets, pending_nset_elset = {}, {}, {}, {}, {}, []
    E = nu = rho = None
    parts = 0
    block, params = None, {}
    buf = []                      # element continuation lines
    for no, raw in enumerate(lines, 1):
        line = raw.strip()
        where = f"{path}:{no}"
        if not line or line.startswith("**"):
            continue
        if line.startswith("*"):
            if buf:
                raise ValidationError(where, "element definition ended with a trailing comma")
            block, params = _params(line)
            if block == "PART":
                parts += 1
                if parts > 1:
                    raise ValidationError(where, "more than one *PART: export the flattened model (one part, no instances)")
            if block == "ELEMENT":
                typ = params.get("TYPE", "").upper()
                if typ not in ELEMENT_TYPES:
                    raise ValidationError(where, f"element type {typ!r} not supported; supported solid tetrahedra: "
                                                 f"{sorted(ELEMENT_TYPES)}")
                params["_type"] = ELEMENT_TYPES[typ]
                if "ELSET" in params:
                    elsets.setdefault(params["ELSET"].upper(), [])
            if block in ("NSET", "ELSET"):
                key = "NSET" if block == "NSET" else "ELSET"
                if key not in params:
                    raise ValidationError(where, f"*{block} without {key}= name")
                target = nsets if block == "NSET" else elsets
                target.setdefault(params[key].upper(), [])
                if block == "NSET" and "ELSET" in params:
                    pending_nset_elset.append((params["NSET"].upper(), params["ELSET"].upper(), where))
                    block = None
            continue
        fields = [f.strip() for f in line.split(",")]
        if block == "NODE":
            if len([f for f in fields if f]) != 4:
                raise ValidationError(where, f"*NODE line: expected 'label, x, y, z', got {line!r}")
            try:
                label, xyz = int(fields[0]), [float(f) for f in fields[1:4]]
            except ValueError:
                raise ValidationError(where, f"*NODE line: expected 'label, x, y, z', got {line!r}") from None
            if label in nodes:
                raise ValidationError(where, f"node {label} defined twice")
            nodes[label] = xyz
            if "NSET" in params:
                nsets.setdefault(params["NSET"].upper(), []).append(label)
        elif block == "ELEMENT":
            if line.endswith(","):
                buf.append(line)
                continue
            vals = _ints(where, (" ".join(buf) + line).replace(" ", ",").split(","))
            buf = []
            typ = params["_type"]
            if len(vals) != NODES[typ] + 1:
                raise ValidationError(where, f"{typ} element: expected a label and {NODES[typ]} nodes, got {len(vals)} values")
            if vals[0] in el_ids:
                raise ValidationError(where, f"element {vals[0]} defined twice")
            el_ids[vals[0]] = typ
            elements.setdefault(typ, []).append(vals)
            if "ELSET" in params:
                elsets[params["ELSET"].upper()].append(vals[0])
        elif block in ("NSET", "ELSET"):
            vals = _ints(where, fields)
            if "GENERATE" in params:
                vals = _generate(where, vals)
            (nsets[params["NSET"].upper()] if block == "NSET" else elsets[params["ELSET"].upper()]).extend(vals)
        elif block == "INSTANCE":
            raise ValidationError(where, "*INSTANCE with a translation/rotation: not supported; export the flattened model")
        elif block == "ELASTIC":
            try:
                E, nu = float(fields[0]), float(fields[1])
            except (ValueError, IndexError):
                raise ValidationError(where, f"*ELASTIC: expected 'E, nu', got {line!r}") from None
            block = None
        elif block == "DENSITY":
            try:
                rho = float(fields[0])
            except ValueError:
                raise ValidationError(where, f"*DENSITY: expected 'rho', got {line!r}") from None
            block = None
    if not nodes:
        raise ValidationError(f"{path}:*NODE", "no nodes found")
    if not elements:
        raise ValidationError(f"{path}:*ELEMENT", f"no supported solid elements found (supported: {sorted(ELEMENT_TYPES)})")
    conn_by_label = {}
    for typ, rows in elements.items():
        for r in rows:
            conn_by_label[r[0]] = r[1:]
    for nset, elset, where in pending_nset_elset:
        if elset not in elsets:
            raise ValidationError(where, f"unknown element set {elset!r}; known: {sorted(elsets)}")
        nsets[nset].extend(sorted({n for e in elsets[elset] for n in conn_by_label.get(e, [])}))
    ids = np.array(sorted(nodes), dtype=np.int64)
    xyz = np.array([nodes[i] for i in ids], dtype=float)
    els = {typ: np.array([r[1:] for r in rows], dtype=np.int64) for typ, rows in elements.items()}
    material = (E, nu, rho) if E is not None and rho is not None else None
    return AbaqusModel(ids, xyz, els, {k: np.array(sorted(set(v)), dtype=np.int64) for k, v in nsets.items()},
                       {k: np.array(sorted(set(v)), dtype=np.int64) for k, v in elsets.items()}, material)


def _mirror(A: sp.csr_matrix) -> sp.csr_matrix:
    lower = sp.tril(A, -1)
    upper = sp.triu(A, 1)
    if lower.nnz == 0 or upper.nnz == 0:
        return (A + A.T - sp.diags(A.diagonal())).tocsr()
    return A.tocsr()


def read_matrix(path, which: str, ids: np.ndarray) -> sp.csr_matrix:
    """Read one Abaqus matrix export (module docstring) as a (3n x 3n) CSR in model units.

    ``which`` is ``"mass"`` or ``"stiffness"`` (the field named in errors); ``ids`` the node
    labels ascending (the equation order)."""
    path = Path(path)
    where = f"model.{which}"
    if not path.is_file():
        raise ValidationError(where, f"file not found: {path}")
    n = 3 * ids.size
    first = ""
    with open(path, encoding="utf-8", errors="replace") as fh:
        for line in fh:
            if line.strip() and not line.startswith("*"):
                first = line.strip()
                break
    ncol = len([f for f in re.split(r"[,\s]+", first) if f])
    if ncol == 3 and "," not in first:
        from exudyn.FEM import FEMinterface
        fem = FEMinterface()
        try:
            (fem.ReadMassMatrixFromAbaqus if which == "mass" else fem.ReadStiffnessMatrixFromAbaqus)(str(path))
        except ValueError as exc:
            raise ValidationError(where, f"{path}: not a 'row column value' coordinate file ({exc})") from exc
        A = fem.massMatrix if which == "mass" else fem.stiffnessMatrix
        A = sp.csr_matrix(A, dtype=float)
        if A.shape[0] > n or A.shape[1] > n:
            raise ValidationError(where, f"the DoF map does not match the matrices: {path.name} has equation "
                                         f"{max(A.shape)}, the model has {ids.size} nodes x 3 = {n} DoF")
        A.resize((n, n))
    elif ncol == 5:
        try:
            t = np.loadtxt(path, delimiter=",", ndmin=2)
        except ValueError as exc:
            raise ValidationError(where, f"{path}: not a 'node, dof, node, dof, value' file ({exc})") from exc
        pos = {int(label): k for k, label in enumerate(ids)}
        dof = t[:, [1, 3]].astype(int)
        if np.any((dof < 1) | (dof > 3)):
            raise ValidationError(where, f"{path}: DoF numbers {sorted(int(x) for x in set(dof.ravel().tolist()) - {1, 2, 3})} found; only "
                                         "translations 1-3 are supported (solid models)")
        try:
            r = np.array([3 * pos[int(a)] for a in t[:, 0]]) + dof[:, 0] - 1
            c = np.array([3 * pos[int(a)] for a in t[:, 2]]) + dof[:, 1] - 1
        except KeyError as exc:
            raise ValidationError(where, f"the DoF map does not match the matrices: node {exc.args[0]} of {path.name} "
                                         "is not in the input file") from None
        A = sp.csr_matrix((t[:, 4], (r, c)), shape=(n, n))
    else:
        raise ValidationError(where, f"{path}: expected 'row column value' (FORMAT=COORDINATE) or 'node, dof, node, "
                                     f"dof, value' (FORMAT=MATRIX INPUT) lines, got {first!r}")
    return _mirror(A)
