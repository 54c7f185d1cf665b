"""Writers for round trips: a :class:`~fem_models.mesh.StructureMesh` as Nastran or Abaqus files.

Each writer also writes the interface description (``interface.toml``) that imports the files
again with :func:`fem_models.io.assemble.import_model`, so that any user sees the expected format.

Nastran (:func:`write_nastran`): ``model.bdf`` bulk data (``GRID`` in the basic system, written
by ``pyyeti.nastran.bulk.wtcard16`` in large fixed field (``GRID*``, 16-character fields,
``format_float16``: 15 significant digits) or in free field (comma separated), ``CTETRA`` (10 or 4
grids, ``wtcard8``), ``PSOLID``, ``MAT1``) and ``model.op4`` with ``MGG``/``KGG`` in the g-set
order (grid ids ascending, 6 components per grid, rotations empty, as Nastran writes a solid model),
double precision binary ``bigmat``, written by :func:`fem_models.io.op4.write_bigmat` (the same
bytes as ``pyyeti.nastran.op4.write(..., sparse="bigmat")``, checked in the tests, without its
per-column densification that makes large models impractical).  Grid id = node number + 1.

Abaqus (:func:`write_abaqus`): ``model.inp`` (``*NODE``, ``*ELEMENT, TYPE=C3D10`` (or C3D4),
``*NSET`` per patch (``CLAMP``, ``GIMBAL-<engine>``, ``ATTACH-<actuator>``, upper case), material,
section and the ``*MATRIX GENERATE`` step that would write the matrices) and ``model_MASS1.mtx`` /
``model_STIF1.mtx`` in ``FORMAT=COORDINATE`` (``row column value``, 1-based equations, lower
triangle, 17 significant digits).  Node label = node number + 1.

Units: any system of :mod:`fem_models.io.units` (``SI``, ``in-lbf-s``, ...): the inverse factors
are applied on writing.
"""
from __future__ import annotations

import io
from pathlib import Path

import numpy as np
import scipy.sparse as sp

from masv.files import atomic_write_text
from masv.validation import ValidationError

from ..mesh import StructureMesh
from ._pyyeti import nastran
from .units import unit_system


def _toml_value(v) -> str:
    if isinstance(v, str):
        return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(v, (list, tuple, np.ndarray)):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    if isinstance(v, (bool, np.bool_)):
        return "true" if v else "false"
    if isinstance(v, (int, np.integer)):
        return str(int(v))
    return repr(float(v))


def _patch_tables(mesh: StructureMesh, key: str, boundary: str = "clamped") -> list:
    """Interface lines of every patch: ids (= node + 1) and the exact weights; free, the node set
    ``clamp`` is the ``[vehicle_interface]`` fitting (:mod:`fem_models.io.interface`)."""
    if boundary not in ("clamped", "free"):
        raise ValidationError("boundary", f"expected 'clamped' or 'free', got {boundary!r}")
    lines = []
    for name, ns in mesh.node_sets.items():
        ids = [int(i) + 1 for i in ns.nodes]
        body = [f"{key} = {_toml_value(ids)}", f"weights = {_toml_value([float(w) for w in ns.weights])}"]
        if name == "clamp":
            lines += ["", "[clamp]" if boundary == "clamped" else "[vehicle_interface]"] + body
        elif name.startswith("gimbal:"):
            lines += ["", "[[gimbal]]", f"engine = {_toml_value(name.split(':', 1)[1])}"] + body
        elif name.startswith("attach:"):
            lines += ["", "[[attach]]", f"actuator = {_toml_value(name.split(':', 1)[1])}"] + body
    return lines


def _material_model(mesh, u):
    return float(mesh.material.E / u.f_E), float(mesh.material.nu), float(mesh.material.rho / u.f_rho)


def _element_block(mesh):
    if "Tet10" in mesh.elements:
        return "Tet10", mesh.elements["Tet10"]
    if "Tet4" in mesh.elements:
        return "Tet4", mesh.elements["Tet4"]
    raise ValidationError("elements", f"the writers take Tet4/Tet10 meshes, got {sorted(mesh.elements)}")


def gset_matrix(A: sp.csr_matrix) -> sp.csr_matrix:
    """Expand a (3n x 3n) translational matrix to the g-set (6n x 6n, rotations empty)."""
    n = A.shape[0] // 3
    keep = (6 * np.arange(n)[:, None] + np.arange(3)[None, :]).ravel()
    P = sp.csr_matrix((np.ones(3 * n), (keep, np.arange(3 * n))), shape=(6 * n, 3 * n))
    return (P @ A @ P.T).tocsr()


def _prepare(mesh: StructureMesh, out_dir, units: str):
    """What every mesh writer starts from: the unit system, the (created) output directory, the
    element block, the node coordinates and the material in the model's units."""
    u = unit_system(units)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    typ, conn = _element_block(mesh)
    return u, out, typ, conn, mesh.nodes / u.f_L, _material_model(mesh, u)


def write_nastran(mesh: StructureMesh, out_dir, *, units: str = "SI", field: str = "large",
                  interface_extra: str = "", boundary: str = "clamped") -> dict:
    """Write ``model.bdf``, ``model.op4`` and ``interface.toml`` to ``out_dir`` (module docstring).

    ``field`` is ``"large"`` (fixed 16-character fields) or ``"free"`` (comma separated).
    Returns ``{"bulk": path, "op4": path, "interface": path}``."""
    bulk, _, _ = nastran()

    from .op4 import write_bigmat

    if field not in ("large", "free"):
        raise ValidationError("field", f"expected 'large' or 'free', got {field!r}")
    u, out, typ, conn, xyz, (E, nu, rho) = _prepare(mesh, out_dir, units)
    f = io.StringIO()
    f.write(f"$ masv export: {mesh.n_nodes} grids, {conn.shape[0]} CTETRA ({typ}), units {u.name}\n"
            f"$ mass and stiffness (g-set, grid ids ascending) in model.op4: MGG, KGG\nBEGIN BULK\n")
    for i, p in enumerate(xyz):
        if field == "large":
            bulk.wtcard16(f, ["GRID*", i + 1, 0, float(p[0]), float(p[1]), float(p[2]), 0])
        else:
            f.write("GRID," + ",".join([str(i + 1), "0"] + [bulk.format_float16(float(x)).strip() for x in p] + ["0"]) + "\n")
    for k, row in enumerate(conn):
        bulk.wtcard8(f, ["CTETRA", k + 1, 1] + [int(j) + 1 for j in row])
    bulk.wtcard8(f, ["PSOLID", 1, 1, 0])
    bulk.wtcard16(f, ["MAT1*", 1, float(E), "", float(nu), float(rho)])
    f.write("ENDDATA\n")
    paths = {"bulk": out / "model.bdf", "op4": out / "model.op4", "interface": out / "interface.toml"}
    atomic_write_text(paths["bulk"], f.getvalue())
    M = gset_matrix(mesh.M / u.f_m)
    K = gset_matrix(mesh.K / u.f_K)
    write_bigmat(paths["op4"], {"MGG": (M, 6), "KGG": (K, 6)})
    lines = [f"# masv import interface for {paths['bulk'].name} + {paths['op4'].name} (written by masv export)",
             'format = "nastran"', f"units = {_toml_value(u.name)}", f"boundary = {_toml_value(boundary)}", "", "[model]",
             'bulk = "model.bdf"', 'matrices = "model.op4"', 'mass = "MGG"', 'stiffness = "KGG"']
    if interface_extra:
        lines += ["", interface_extra.rstrip()]
    lines += _patch_tables(mesh, "grids", boundary)
    atomic_write_text(paths["interface"], "\n".join(lines) + "\n")
    return paths


def _nset_name(name: str) -> str:
    return name.replace(":", "-").upper()


def _write_lines_of(fh, ids, per_line=16):
    for k in range(0, len(ids), per_line):
        fh.write(", ".join(str(int(i)) for i in ids[k:k + per_line]) + "\n")


def write_mtx(A: sp.csr_matrix, path) -> Path:
    """Lower triangle of ``A`` as ``row column value`` lines (1-based, FORMAT=COORDINATE)."""
    L = sp.tril(A).tocoo()
    order = np.lexsort((L.col, L.row))
    data = np.column_stack([L.row[order] + 1, L.col[order] + 1, L.data[order]])
    buf = io.StringIO()
    np.savetxt(buf, data, fmt=["%d", "%d", "%.17e"])
    atomic_write_text(path, buf.getvalue())
    return Path(path)


def write_abaqus(mesh: StructureMesh, out_dir, *, units: str = "SI", interface_extra: str = "",
                 boundary: str = "clamped") -> dict:
    """Write ``model.inp``, ``model_MASS1.mtx``, ``model_STIF1.mtx`` and ``interface.toml``."""
    u, out, typ, conn, xyz, (E, nu, rho) = _prepare(mesh, out_dir, units)
    f = io.StringIO()
    f.write(f"*HEADING\nmasv export: {mesh.n_nodes} nodes, {conn.shape[0]} {typ}, units {u.name}\n")
    f.write("*NODE, NSET=NALL\n")
    for i, p in enumerate(xyz):
        f.write(f"{i + 1}, {float(p[0])!r}, {float(p[1])!r}, {float(p[2])!r}\n")
    f.write(f"*ELEMENT, TYPE={'C3D10' if typ == 'Tet10' else 'C3D4'}, ELSET=EALL\n")
    for k, row in enumerate(conn):
        ids = [k + 1] + [int(j) + 1 for j in row]
        head, tail = ids[:8], ids[8:]            # at most 16 entries per data line: split after 8
        f.write(", ".join(map(str, head)) + ("," if tail else "") + "\n")
        if tail:
            f.write(", ".join(map(str, tail)) + "\n")
    for name, ns in mesh.node_sets.items():
        f.write(f"*NSET, NSET={_nset_name(name)}\n")
        _write_lines_of(f, ns.nodes + 1)
    f.write(f"*MATERIAL, NAME=STRUCTURE\n*ELASTIC\n{E!r}, {nu!r}\n*DENSITY\n{rho!r}\n"
            "*SOLID SECTION, ELSET=EALL, MATERIAL=STRUCTURE\n"
            "*STEP\n*MATRIX GENERATE, STIFFNESS, MASS\n*MATRIX OUTPUT, STIFFNESS, MASS, FORMAT=COORDINATE\n*END STEP\n")
    paths = {"input": out / "model.inp", "mass": out / "model_MASS1.mtx", "stiffness": out / "model_STIF1.mtx",
             "interface": out / "interface.toml"}
    atomic_write_text(paths["input"], f.getvalue())
    write_mtx(mesh.M / u.f_m, paths["mass"])
    write_mtx(mesh.K / u.f_K, paths["stiffness"])
    lines = [f"# masv import interface for {paths['input'].name} (written by masv export)",
             'format = "abaqus"', f"units = {_toml_value(u.name)}", f"boundary = {_toml_value(boundary)}", "", "[model]",
             'input = "model.inp"', 'mass = "model_MASS1.mtx"', 'stiffness = "model_STIF1.mtx"']
    if interface_extra:
        lines += ["", interface_extra.rstrip()]
    lines += _patch_tables(mesh, "nodes", boundary)
    atomic_write_text(paths["interface"], "\n".join(lines) + "\n")
    return paths


def write_modes_op4(out_dir, system, w2: np.ndarray, V: np.ndarray, *, units: str = "SI",
                    angle_points: dict | None = None, first_spoint: int = 900001) -> dict:
    """Write modes of the system (``w2`` (k,) omega^2, ``V`` (nq, k) M-orthonormal, SI) as Nastran
    would for the modal route (:mod:`fem_models.io.modal`): ``modes.op4`` with ``PHG`` (g-set
    rows: 6 per grid, ids ``1..n`` as :func:`write_nastran` numbers them, rotations zero; then one
    scalar point per gimbal angle) and ``LAMA`` (k x 1), and ``modes_dofmap.csv`` naming the rows.

    ``angle_points``: engine -> (pitch, yaw) scalar-point ids (default consecutive from
    ``first_spoint``).  Returns ``{"modes": path, "dofmap": path, "angle_points": {...}}``."""
    from .op4 import write_bigmat

    u = unit_system(units)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    n = system.mesh.n_nodes
    k = V.shape[1]
    us = (system.S @ V) * np.sqrt(u.f_m)                   # model units (mass-normalised shapes)
    if angle_points is None:
        angle_points = {e.name: (first_spoint + 2 * i, first_spoint + 2 * i + 1) for i, e in enumerate(system.engines)}
    sps = sorted((sp_id, e.beta_index[j]) for e in system.engines for j, sp_id in enumerate(angle_points[e.name]))
    phg = np.zeros((6 * n + len(sps), k))
    for c in range(3):
        phg[c:6 * n:6] = us[c::3]
    for r, (_, qi) in enumerate(sps):
        phg[6 * n + r] = V[qi] * np.sqrt(u.f_m) * u.f_L
    paths = {"modes": out / "modes.op4", "dofmap": out / "modes_dofmap.csv"}
    write_bigmat(paths["modes"], {"PHG": (sp.csr_matrix(phg), 2), "LAMA": (sp.csr_matrix(np.asarray(w2, float)[:, None]), 2)})
    rows = [f"{g},{c}" for g in range(1, n + 1) for c in range(1, 7)] + [f"{s},0" for s, _ in sps]
    atomic_write_text(paths["dofmap"], "grid,component\n" + "\n".join(rows) + "\n")
    paths["angle_points"] = dict(angle_points)
    return paths
