"""Imported solid model + interface description -> validated :class:`~fem_models.mesh.StructureMesh`.

:func:`import_model` reads the files an :class:`~fem_models.io.interface.Interface` names, converts
to SI (:mod:`fem_models.io.units`), maps ids to 0-based node numbers (ids ascending: the Nastran
g-set order, the Abaqus equation order), builds the flat boundary triangles of the tetrahedra,
the patches ``clamp``, ``gimbal:<engine>``, ``attach:<actuator>`` with their weights, and checks
what a wrong file or a wrong map would break before any expensive work downstream:

* symmetric M and K, positive diagonals (:class:`StructureMesh`);
* rigid-body consistency of K: for the 6 rigid motions ``r`` of the free structure (built from the
  grid coordinates) ``|K r| <= RIGID_TOL |K| |r|``: a DoF map that does not match the matrices
  (permuted nodes, wrong order of components) fails here;
* K positive semi-definite with the boundary's null space (:mod:`fem_models.io.inertia`: MKL
  PARDISO's inertia of the stiffness held on the clamp, or, free, on a statically determinate
  support): "indefinite K" naming the number of negative eigenvalues, or "a mechanism" naming the
  zero-frequency modes beyond the boundary's (none clamped, the 6 rigid-body modes free);
* patches: ids in the model, disjoint, non-collinear, centroid on the hardware point (1e-9 m)
  when a hardware description is named (:func:`fem_models.structures.check_node_sets`).
"""
from __future__ import annotations

import hashlib
from pathlib import Path

import numpy as np
import scipy.sparse as sp

from masv.validation import ValidationError

from ..hardware import MaterialParams, load_hardware
from ..mesh import NodeSet, StructureMesh
from .inertia import check_semidefinite, determinate_support
from .interface import Interface, load_interface

RIGID_TOL = 1e-8
# Tet4 faces, and Tet10 faces as (corner a, b, c, mid ab, bc, ca) in the Abaqus C3D10 / Exudyn order
_TET_FACES = np.array([[0, 1, 2, 4, 5, 6], [0, 1, 3, 4, 8, 7], [1, 2, 3, 5, 9, 8], [0, 2, 3, 6, 9, 7]])


def boundary_trigs(elements: dict) -> np.ndarray:
    """Flat 3-node triangles of the boundary faces (faces used by one tetrahedron only); each
    6-node face of a Tet10 split in four as :mod:`fem_models.structures` does."""
    out = []
    for typ, conn in elements.items():
        cols = _TET_FACES[:, :3] if typ == "Tet4" else _TET_FACES
        faces = conn[:, cols].reshape(-1, cols.shape[1])
        key = np.sort(faces[:, :3], axis=1)
        _, inv, cnt = np.unique(key, axis=0, return_inverse=True, return_counts=True)
        f = faces[cnt[inv.ravel()] == 1]
        if typ == "Tet4":
            out.append(f)
        else:
            a, b, c, ab, bc, ca = f.T
            out.append(np.stack([np.column_stack([a, ab, ca]), np.column_stack([ab, b, bc]),
                                 np.column_stack([ab, bc, ca]), np.column_stack([ca, bc, c])], axis=1).reshape(-1, 3))
    return np.concatenate(out).astype(np.int64)


def area_weights(trigs: np.ndarray, nodes: np.ndarray, members: np.ndarray, where: str) -> np.ndarray:
    """Area weights (a third of each boundary triangle's area to each corner) of the nodes
    ``members``, from the boundary triangles whose three corners are all members."""
    inside = np.zeros(nodes.shape[0], bool)
    inside[members] = True
    t = trigs[inside[trigs].all(axis=1)]
    if t.size == 0:
        raise ValidationError(f"{where}.weights", "'area' weights need boundary faces inside the patch; none found")
    area = 0.5 * np.linalg.norm(np.cross(nodes[t[:, 1]] - nodes[t[:, 0]], nodes[t[:, 2]] - nodes[t[:, 0]]), axis=1)
    w = np.zeros(nodes.shape[0])
    np.add.at(w, t.ravel(), np.repeat(area / 3.0, 3))
    w = w[members]
    if np.any(w <= 0):
        bad = int(np.sum(w <= 0))
        raise ValidationError(f"{where}.weights", f"'area' weights: {bad} node(s) of the patch lie on no boundary face "
                                                  "of the patch (interior or mid-side-only nodes); give explicit weights")
    return w


def rigid_modes(nodes: np.ndarray) -> np.ndarray:
    """(3n, 6) rigid translations and rotations (about the centroid) of free 3-DoF nodes."""
    d = nodes - nodes.mean(axis=0)
    n = nodes.shape[0]
    R = np.zeros((3 * n, 6))
    for i in range(3):
        R[i::3, i] = 1.0
        e = np.zeros(3)
        e[i] = 1.0
        R[:, 3 + i] = np.cross(e, d).ravel()
    return R


def check_rigid_body(K: sp.csr_matrix, nodes: np.ndarray, where: str = "model.stiffness") -> float:
    """``max_k |K r_k| / (|K|_max-row-sum |r_k|)`` over the rigid motions; error above ``RIGID_TOL``."""
    R = rigid_modes(nodes)
    Knorm = abs(K).sum(axis=1).max()
    res = np.max(np.abs(K @ R), axis=0) / (Knorm * np.max(np.abs(R), axis=0))
    worst = float(res.max())
    if worst > RIGID_TOL:
        which = ["x", "y", "z", "rx", "ry", "rz"][int(np.argmax(res))]
        raise ValidationError(where, f"the stiffness resists a rigid-body motion ({which}: relative residual {worst:.2e} > "
                                     f"{RIGID_TOL:g}): the DoF map does not match the matrices (node order, component "
                                     "order or coordinates), or the matrix is not that of the free structure")
    return worst


def held_dofs(nodes: np.ndarray, clamp_nodes: np.ndarray, boundary: str = "clamped") -> np.ndarray:
    """DoF held in the semi-definite check: the clamp's (clamped), or a statically determinate
    support of 6 DoF (free, :func:`fem_models.io.inertia.determinate_support`)."""
    if boundary == "free":
        return determinate_support(nodes)
    return (3 * np.asarray(clamp_nodes, dtype=np.int64)[:, None] + np.arange(3)).ravel()


def _patch_nodes(spec, where, pos, nsets, kind="grids") -> np.ndarray:
    if spec.nset:
        key = spec.nset.upper()
        if key not in nsets:
            raise ValidationError(f"{where}.nset", f"no node set {spec.nset!r} in the model; known: {sorted(nsets)}")
        ids = np.asarray(nsets[key])
    else:
        ids = np.asarray(spec.ids)
    missing = [int(i) for i in ids if int(i) not in pos]
    if missing:
        raise ValidationError(where, f"{len(missing)} {kind} named in the interface are not in the model: {missing[:10]}")
    return np.array([pos[int(i)] for i in ids], dtype=np.int64)


def _where(name: str, interface: Interface) -> str:
    if name == "clamp":
        return "clamp" if interface.boundary == "clamped" else "vehicle_interface"
    kind = name.split(":", 1)[0]
    names = [p.name for p in interface.patches if p.name.startswith(kind + ":")]
    return f"{kind}[{names.index(name)}]"


def build_mesh(interface: Interface, ids: np.ndarray, xyz_model: np.ndarray, elements_ids: dict,
               M_model: sp.csr_matrix, K_model: sp.csr_matrix, material_model, nsets: dict | None = None,
               provenance: dict | None = None, hardware=None) -> StructureMesh:
    """Convert to SI and assemble the validated :class:`StructureMesh` (module docstring)."""
    u = interface.units
    pos = {int(i): k for k, i in enumerate(ids)}
    nodes = np.asarray(xyz_model, float) * u.f_L
    elements = {}
    for typ, conn in elements_ids.items():
        flat = conn.ravel()
        missing = sorted({int(i) for i in flat if int(i) not in pos})
        if missing:
            raise ValidationError(f"elements[{typ}]", f"elements reference {len(missing)} undefined nodes: {missing[:10]}")
        elements[typ] = np.array([pos[int(i)] for i in flat], dtype=np.int64).reshape(conn.shape)
    M = (M_model * u.f_m).tocsr()
    K = (K_model * u.f_K).tocsr()
    n3 = 3 * ids.size
    if M.shape != (n3, n3):
        raise ValidationError("model.mass", f"the DoF map does not match the matrices: {M.shape[0]} x {M.shape[1]}, "
                                            f"{ids.size} nodes x 3 = {n3} DoF")
    trigs = boundary_trigs(elements)
    if interface.material is not None:
        E, nu, rho = interface.material["E"], interface.material["nu"], interface.material["rho"]
    elif material_model is not None:
        E, nu, rho = material_model
    else:
        raise ValidationError("material", "no material in the model (MAT1 / *ELASTIC + *DENSITY) and no [material] "
                                          "table in the interface: give E, nu, rho in the model's units")
    material = MaterialParams(E=E * u.f_E, nu=nu, rho=rho * u.f_rho)
    node_sets = {}
    owner = {}
    for spec in interface.patches:
        where = _where(spec.name, interface)
        if spec.single:
            raise ValidationError(f"{where}.grid", "a single-grid interface needs the matrix route (a Nastran model)")
        idx = _patch_nodes(spec, where, pos, nsets or {}, "grids" if interface.format == "nastran" else "nodes")
        for i in idx:
            if int(i) in owner:
                kind = "grid" if interface.format == "nastran" else "node"
                raise ValidationError(where, f"overlapping patches: {kind} {int(ids[i])} is also in {owner[int(i)]!r}")
            owner[int(i)] = spec.name
        if spec.weights == "uniform":
            w = np.ones(idx.size)
        elif spec.weights == "area":
            w = area_weights(trigs, nodes, idx, where)
        else:
            w = np.asarray(spec.weights, float)
        order = np.argsort(idx)
        node_sets[spec.name] = NodeSet(spec.name, idx[order], w[order] / w.sum())
    from ..structures import check_node_sets
    points = {}
    if hardware is not None:
        for e in hardware.engines:
            points[f"gimbal:{e.name}"] = e.gimbal
        for a in hardware.actuators:
            points[f"attach:{a.name}"] = a.structure_point
        for name in points:
            if name not in node_sets:
                raise ValidationError("interface", f"the hardware needs a patch {name!r}; the interface defines "
                                                   f"{sorted(node_sets)}")
        for spec in interface.patches:
            if spec.axes is not None:
                e = hardware.engine(spec.name.split(":", 1)[1])
                for label, given, hw in (("pitch_axis", spec.axes[0], e.pitch_axis), ("yaw_axis", spec.axes[1], e.yaw_axis)):
                    if np.max(np.abs(np.asarray(given) - np.asarray(hw))) > 1e-9:
                        raise ValidationError(f"{_where(spec.name, interface)}.{label}",
                                              f"{list(given)} differs from the hardware's {e.name} {label} {list(np.asarray(hw))}")
    check_node_sets(node_sets, nodes, points)
    prov = {"importer": f"fem_models.io ({interface.format})", "units": u.describe(),
            "interface": interface.source, "n_nodes": f"{ids.size}", "n_dofs": f"{n3}", "boundary": interface.boundary}
    prov.update(provenance or {})
    mesh = StructureMesh(nodes=nodes, M=M, K=K, elements=elements, surface_trigs=trigs, node_sets=node_sets,
                         material=material, provenance=prov)
    check_rigid_body(mesh.K, mesh.nodes)
    check_semidefinite(mesh.K, held_dofs(mesh.nodes, mesh.node_sets["clamp"].nodes, interface.boundary), mesh.M,
                       boundary=interface.boundary)
    from .matrix_route import check_mass                  # a solid's mass has no legitimate zero mode
    check_mass(M_model.tocsr(), np.column_stack([np.repeat(ids, 3), np.tile([1, 2, 3], ids.size)]))
    return mesh


def _sha(path: Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for chunk in iter(lambda: fh.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


def imported_content_sha256(path) -> str:
    """SHA-256 of what an imported structure file is made of: the ``.npz`` itself, or an interface
    ``.toml`` and every model file it names (in key order), so a moved file keeps its hash and an
    edited one changes it."""
    path = Path(path)
    h = hashlib.sha256(_sha(path).encode())
    if path.suffix == ".toml":
        for k, v in sorted(load_interface(path).model.items()):
            h.update(k.encode())
            h.update(_sha(Path(v)).encode() if Path(v).is_file() else b"missing")
    return h.hexdigest()


def imported_dofs(path) -> int | None:
    """FE DoF of an imported structure file without loading its matrices (``.npz``: the node
    array's header), or None for an interface ``.toml`` (known only once it is read)."""
    path = Path(path)
    if path.suffix != ".npz":
        return None
    try:
        with np.load(path, allow_pickle=False) as d:
            return 3 * int(d["nodes"].shape[0])
    except Exception as exc:                    # zip, key or header errors: not a masv-femesh file
        raise ValidationError(str(path), f"not a readable masv-femesh file ({type(exc).__name__}: {exc})") from exc


def import_model(interface, *, hardware=None) -> StructureMesh:
    """Read the model an interface (an :class:`Interface` or a TOML path) describes -> StructureMesh."""
    if not isinstance(interface, Interface):
        interface = load_interface(interface)
    if hardware is None and interface.hardware is not None:
        hardware = load_hardware(interface.hardware)
    files = {k: str(v) for k, v in interface.model.items()}
    prov = {f"file.{k}": f"{Path(v).name} sha256 {_sha(Path(v))}" for k, v in files.items() if Path(v).is_file()}
    if interface.format == "nastran" and interface.names.get("component") == "craig-bampton":
        from .cb_mesh import cb_mesh
        return cb_mesh(interface, hardware, prov)
    if interface.format == "nastran" and _matrix_route(interface):
        from .gset_mesh import gset_mesh
        return gset_mesh(interface, hardware, prov)
    if interface.format == "nastran":
        from .nastran import read_bulk, read_matrices, translational_dofs
        bulk = read_bulk(interface.model["bulk"])
        M, K = read_matrices(interface.model["matrices"], interface.names.get("mass:written", interface.names["mass"]),
                             interface.names.get("stiffness:written", interface.names["stiffness"]))
        if "dofmap" in interface.model:                      # the rows named by USET / EQEXIN / CSV
            from .dofmap import read_dof_map, solid_translations
            dmap = read_dof_map(interface.model["dofmap"], interface.names["dofmap_set"])
            M, K = solid_translations(M, K, dmap, bulk.ids)
            dof_map = f"{dmap.source}: {dmap.size} rows"
        else:
            M, K, dof_map = translational_dofs(bulk.ids, M, K)
        if not bulk.elements:
            raise ValidationError("model.bulk", "no CTETRA cards: the importer takes solid tetrahedral models "
                                                "(CTETRA with 4 or 10 grids)")
        material = None
        if len(bulk.materials) == 1:
            material = next(iter(bulk.materials.values()))
            if not np.all(np.isfinite(material)):
                material = None
        prov.update({"dof_map": dof_map, "matrices": f"{interface.names['mass'].upper()}, "
                                                     f"{interface.names['stiffness'].upper()}"})
        return build_mesh(interface, bulk.ids, bulk.xyz, bulk.elements, M, K, material, None, prov, hardware)
    from .abaqus import read_input, read_matrix
    model = read_input(interface.model["input"])
    M = read_matrix(interface.model["mass"], "mass", model.ids)
    K = read_matrix(interface.model["stiffness"], "stiffness", model.ids)
    prov["dof_map"] = "3 per node, node labels ascending (Abaqus equation order)"
    return build_mesh(interface, model.ids, model.xyz, model.elements, M, K, model.material, model.nsets, prov, hardware)


def _matrix_route(interface: Interface) -> bool:
    """A Nastran model goes the matrix route (:mod:`fem_models.io.matrix_route`) unless it is a
    solid CTETRA model with 3-DoF grids in basic: any single-grid interface, DMIG matrices, a
    non-solid or rigid element, a scalar point, a displacement or curvilinear coordinate system."""
    from .nastran import split_cards
    if any(p.single for p in interface.patches) or interface.model["matrices"].suffix.lower() != ".op4":
        return True
    path = Path(interface.model["bulk"])
    if not path.is_file() or "modes" in interface.model or "dofmap" in interface.model:
        return False                      # the solid route names the missing file / reads the maps
    import re
    text = re.split(r"^\s*BEGIN\s+BULK.*$", path.read_text(encoding="utf-8", errors="replace"), maxsplit=1,
                    flags=re.I | re.M)[-1]
    groups = split_cards(text) or {}
    if "CTETRA" not in groups:
        return True
    return any(n in groups for n in ("CQUAD4", "CTRIA3", "CBAR", "CBEAM", "CROD", "CELAS1", "CELAS2", "CONM2", "RBE2",
                                     "SPOINT", "CORD2C", "CORD2S", "CORD1R", "CORD1C", "CORD1S", "SPC1"))


def imported_structure(path, hardware) -> StructureMesh:
    """The structure of a case whose ``[hardware.structure]`` names an imported model ``file``.

    ``path`` is a ``masv-femesh`` ``.npz`` file (written by ``masv import``; loaded and validated by
    ``fem_models.mesh.load_mesh``: shapes, symmetry, patches) or an interface description ``.toml``
    imported on the fly (:func:`import_model`, every check of the module docstring).  Either way
    the mesh is checked against the case's hardware: a ``gimbal:<engine>`` patch per engine and an
    ``attach:<actuator>`` patch per actuator, centred on the hardware points to 1e-9 m
    (:func:`fem_models.structures.check_node_sets`).  The drop-in for
    ``build_structure(hardware, maxh=...)`` in ``verification.formulations.build``."""
    from ..mesh import load_mesh
    from ..structures import check_node_sets

    path = Path(path)
    mesh = import_model(path, hardware=hardware) if path.suffix == ".toml" else load_mesh(path)
    boundary = mesh.provenance.get("boundary", "clamped")
    if boundary != hardware.boundary:
        raise ValidationError("structure.boundary", f"the case's structure is {hardware.boundary}, the imported model "
                                                    f"{path.name} was imported {boundary} (its interface's boundary)")
    points = {f"gimbal:{e.name}": e.gimbal for e in hardware.engines}
    points.update({f"attach:{a.name}": a.structure_point for a in hardware.actuators})
    try:
        check_node_sets(mesh.node_sets, mesh.nodes, points)
    except ValidationError as exc:
        raise exc.in_file(path) from exc
    mesh.provenance.setdefault("imported_from", f"{path.name} sha256 {_sha(path)}")
    return mesh
