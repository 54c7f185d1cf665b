"""A matrix-route Nastran model (any elements, :mod:`fem_models.io.matrix_route`) as a validated
:class:`~fem_models.mesh.StructureMesh` with the interface's patches.

Mesh nodes: the grids that keep their translations (ids ascending), then three triad nodes per
single-grid interface (in the order of the interface: clamp, gimbals, attachments).  Patches of
several grids take their weights as in the solid route ("uniform", a list, or "area" over the
shell faces in the patch); a single-grid interface is the patch of its triad, uniform weights, its
centroid the grid.  Checks: the patches' grids exist, are not RBE2 dependents or condensed, are
disjoint (named by grid id), centred on the hardware points when a hardware file is named; K
positive semi-definite with the boundary's null space (:mod:`fem_models.io.inertia`, on the
condensed model with the single grids' 6 DoF, before the triads).
"""
from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from masv.validation import ValidationError

from ..hardware import MaterialParams
from ..mesh import NodeSet, StructureMesh
from .gset import read_gset_bulk, rbe2_map, to_basic
from .inertia import check_semidefinite
from .matrix_route import (TRIAD_RADIUS, claim_grids, _constrained, _labelled, bulk_mass, check_mass, condense, gset_order, read_gset_matrices,
                           triad_map, triad_offsets)


def _patch_grids(interface, model, dependents: set) -> dict:
    """{patch name: grid ids}; unknown, dependent or shared grids refused by id."""
    known = set(int(g) for g in model.ids)
    owner = {}
    out = {}
    for p in interface.patches:
        where = _where(p, interface)
        if p.nset:
            raise ValidationError(f"{where}.nset", "a Nastran model names its patch grids: 'grids = [...]' or 'grid = N'")
        missing = [g for g in p.ids if g not in known]
        if missing:
            raise ValidationError(where, f"{len(missing)} grids named in the interface are not in the bulk data: {missing[:10]}")
        dep = [g for g in p.ids if g in dependents]
        if dep:
            raise ValidationError(where, f"grid {dep[0]} is a dependent grid of an RBE2: name its independent grid")
        claim_grids(owner, p.name, p.ids, where)
        out[p.name] = list(p.ids)
    return out


def _where(p, interface) -> str:
    from .assemble import _where as w
    return w(p.name, interface)


def reduce_gset(interface):
    """Steps 1-3 of :mod:`fem_models.io.matrix_route` on the interface's files: the condensed model
    (``lab`` (n, 2) grid and basic component of each row, ``K``, ``M``, model units) with the
    single-grid interfaces' 6 DoF, and what was done (a namespace)."""
    from types import SimpleNamespace
    model = read_gset_bulk(interface.model["bulk"])
    mats = read_gset_matrices(interface)
    if not sp.issparse(mats[0]):                     # DMIG: labelled rows, ids ascending
        M, K = _labelled(mats[0], model, "mass"), _labelled(mats[1], model, "stiffness")
    else:
        M, K = mats
    model, rigid, Kb = gset_order(model, K)
    Mb = to_basic(M, model)
    G, keep = rbe2_map(model)
    dependents = {int(model.dof[k, 0]) for k in set(range(model.size)) - set(keep.tolist())}
    grids = _patch_grids(interface, model, dependents)
    singles = {p.name: p.ids[0] for p in interface.patches if p.single}
    clamp = set(grids["clamp"]) if "clamp" not in singles else set()
    f = _constrained(model, keep, clamp, str(model.source))
    Gf = G[:, f]
    Kn, Mn = (Gf.T @ Kb @ Gf).tocsr(), (Gf.T @ Mb @ Gf).tocsr()
    labels = model.dof[keep[f]]
    c = condense(Kn, Mn, labels, set(singles.values()), clamp)
    lab = labels[c["t"]]
    check_mass(c["M"], lab)
    for name, g in singles.items():
        if int(np.sum(lab[:, 0] == g)) != 6:
            raise ValidationError(_where(interface.patch(name), interface),
                                  f"single-grid interface {g} has {int(np.sum(lab[:, 0] == g))} free components after "
                                  "the SPCs: it needs its 6 (do not SPC an interface grid; the clamp holds it)")
    return SimpleNamespace(model=model, rigid=rigid, Mb=Mb, keep=keep, f=f, grids=grids, singles=singles, clamp=clamp,
                           c=c, lab=lab, K=c["K"], M=c["M"])


def gset_mesh(interface, hardware=None, provenance: dict | None = None) -> StructureMesh:
    """Read, reduce and assemble a matrix-route model (module docstring)."""
    r = reduce_gset(interface)
    model, rigid, Mb, keep, f, grids, singles, clamp, c, lab = (r.model, r.rigid, r.Mb, r.keep, r.f, r.grids, r.singles,
                                                                r.clamp, r.c, r.lab)
    u = interface.units
    pos = {int(g): k for k, g in enumerate(model.ids)}
    trans = sorted({int(g) for g, cc in lab if 1 <= cc <= 3 and g not in singles.values()})
    n_tr = len(trans)
    size = max(np.ptp(model.xyz, axis=0).max(), 1e-300)
    radius = TRIAD_RADIUS * size
    nodes = [model.xyz[pos[g]] for g in trans]
    rows, cols, vals = [], [], []                      # P: mesh DoF -> condensed rows
    at = {(int(g), int(cc)): k for k, (g, cc) in enumerate(lab)}
    for i, g in enumerate(trans):
        for cc in (1, 2, 3):
            rows.append(at[(g, cc)])
            cols.append(3 * i + cc - 1)
            vals.append(1.0)
    Rp = triad_map(radius)
    triad_nodes = {}
    for k, (name, g) in enumerate(singles.items()):
        base = n_tr + 3 * k
        triad_nodes[name] = np.arange(base, base + 3)
        nodes.extend(model.xyz[pos[g]] + triad_offsets(radius))
        for a in range(6):
            for b in range(9):
                rows.append(at[(g, a + 1)])
                cols.append(3 * base + b)
                vals.append(Rp[a, b])
    nodes = np.array(nodes) * u.f_L
    P = sp.csr_matrix((vals, (rows, cols)), shape=(len(lab), nodes.size))
    Km, Mm = (P.T @ c["K"] @ P).tocsr() * u.f_K, (P.T @ c["M"] @ P).tocsr() * u.f_m
    _semidefinite(c, lab, clamp, singles, interface)
    mesh_pos = {g: i for i, g in enumerate(trans)}
    node_sets = _node_sets(interface, grids, singles, triad_nodes, mesh_pos, nodes, model)
    elements, trigs = _elements(model, mesh_pos)
    zero_m = int(np.sum(np.abs(Mb.diagonal()) == 0))
    prov = {"importer": "fem_models.io (nastran, matrix route)", "units": u.describe(), "interface": interface.source,
            "n_nodes": f"{nodes.shape[0]}", "n_dofs": f"{nodes.size}", "boundary": interface.boundary,
            "gset": f"{model.size} rows ({model.ids.size} grids, {model.spoints.size} scalar points), order "
                    f"{model.order}, rigid-body residual {rigid:.1e}",
            "rbe2": f"{len(model.rbe2)} applied ({model.size - keep.size} dependent DoF)",
            "spc": f"{keep.size - f.size} DoF held", "singular_mass": f"{zero_m} g-set DoF without mass",
            "condensed": f"{c['condensed']} massless DoF condensed exactly, {c['dropped']} without stiffness or mass dropped",
            "single_grid_interfaces": ", ".join(f"{n}: grid {g} (triad radius {radius * u.f_L:.4g} m)"
                                                for n, g in singles.items()) or "none",
            "cards": ", ".join(f"{k} {v}" for k, v in sorted(model.cards.items()))}
    m_bulk = bulk_mass(interface.model["bulk"])
    if m_bulk is not None:
        prov["bulk_mass_kg"] = repr(float(m_bulk * u.f_m))
    prov.update(provenance or {})
    material = MaterialParams(**_material(model, interface, u)) if _material(model, interface, u) else MaterialParams()
    mesh = StructureMesh(nodes=nodes, M=Mm, K=Km, elements=elements, surface_trigs=trigs, node_sets=node_sets,
                         material=material, provenance=prov)
    if hardware is not None:
        _check_points(mesh, hardware)
    return mesh


def _semidefinite(c: dict, lab: np.ndarray, clamp: set, singles: dict, interface) -> None:
    """K of the condensed model (single grids with their 6 DoF) held on the clamp (all components
    of a single-grid clamp) or, free, on a statically determinate support."""
    from .inertia import determinate_support
    if interface.boundary == "clamped":
        g0 = singles.get("clamp")
        held = np.flatnonzero([(g in clamp and cc <= 3) or g == g0 for g, cc in lab])
    else:
        tr = np.flatnonzero((lab[:, 1] >= 1) & (lab[:, 1] <= 3))
        grids = sorted({int(g) for g in lab[tr, 0]})
        at = {(int(g), int(cc)): k for k, (g, cc) in enumerate(lab)}
        held_local = determinate_support(_grid_xyz(interface, grids))
        held = np.array([at[(grids[d // 3], d % 3 + 1)] for d in held_local], dtype=np.int64)
    check_semidefinite(c["K"], held, c["M"], boundary=interface.boundary)


def _grid_xyz(interface, grids):
    from .gset import read_gset_bulk as rd
    m = rd(interface.model["bulk"])
    pos = {int(g): k for k, g in enumerate(m.ids)}
    return m.xyz[[pos[g] for g in grids]]


def _node_sets(interface, grids, singles, triad_nodes, mesh_pos, nodes, model) -> dict:
    from .assemble import area_weights
    out = {}
    for p in interface.patches:
        where = _where(p, interface)
        if p.single:
            out[p.name] = NodeSet(p.name, triad_nodes[p.name], np.full(3, 1.0 / 3.0))
            continue
        lost = [g for g in grids[p.name] if g not in mesh_pos]
        if lost:
            raise ValidationError(where, f"grid {lost[0]} has no mass and no translations kept: it is condensed; a patch "
                                         "needs grids that carry mass (or name one grid: grid = N)")
        idx = np.array([mesh_pos[g] for g in grids[p.name]], dtype=np.int64)
        if p.weights == "uniform":
            w = np.ones(idx.size)
        elif p.weights == "area":
            w = area_weights(_shell_trigs(model, mesh_pos), nodes, idx, where)
        else:
            w = np.asarray(p.weights, float)
        o = np.argsort(idx)
        out[p.name] = NodeSet(p.name, idx[o], w[o] / w.sum())
    return out


def _shell_trigs(model, mesh_pos) -> np.ndarray:
    tri = []
    for typ, conn in model.elements.items():
        ok = [row for row in conn if all(int(g) in mesh_pos for g in row)]
        if typ == "Quad4":
            tri += [[mesh_pos[int(r[0])], mesh_pos[int(r[1])], mesh_pos[int(r[2])]] for r in ok]
            tri += [[mesh_pos[int(r[0])], mesh_pos[int(r[2])], mesh_pos[int(r[3])]] for r in ok]
        elif typ == "Tri3":
            tri += [[mesh_pos[int(g)] for g in r] for r in ok]
    return np.array(tri, dtype=np.int64).reshape(-1, 3)


def _elements(model, mesh_pos) -> tuple:
    """Drawn elements on the mesh nodes (those whose grids are all mesh nodes) and the shells'
    triangles."""
    out = {}
    for typ, conn in model.elements.items():
        ok = [[mesh_pos[int(g)] for g in row] for row in conn if all(int(g) in mesh_pos for g in row)]
        if ok:
            out[typ] = np.array(ok, dtype=np.int64)
    if not out:
        raise ValidationError("model.bulk", "no CQUAD4, CTRIA3, CBAR, CBEAM or CROD between grids that keep their "
                                            "translations: nothing to draw the structure with")
    return out, _shell_trigs(model, mesh_pos)


def _material(model, interface, u):
    if interface.material is not None:
        m = interface.material
        return {"E": m["E"] * u.f_E, "nu": m["nu"], "rho": m["rho"] * u.f_rho}
    return None


def _check_points(mesh, hardware) -> None:
    from ..structures import check_node_sets
    points = {f"gimbal:{e.name}": e.gimbal for e in hardware.engines}
    points.update({f"attach:{a.name}": a.structure_point for a in hardware.actuators})
    check_node_sets(mesh.node_sets, mesh.nodes, points)
