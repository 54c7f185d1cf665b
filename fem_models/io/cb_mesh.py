"""A Craig-Bampton component (:mod:`fem_models.io.craig_bampton`) as a
:class:`~fem_models.mesh.StructureMesh`, so that both formulations take it unchanged.

Why a mesh, and not new coordinates in the FE system
----------------------------------------------------
MASV's modes and exact residual (:mod:`fem_models.modes`), the checks (mass, geometry, rigid-body
motion, compliance) and Exudyn's linear structure body all start from a mesh of 3-DoF nodes whose
rigid motions are ``u_i = t + theta x x_i``.  A Craig-Bampton component is a small FE model in
coordinates ``x = [u_b; q]`` (6 per b-set grid, basic; the fixed-interface modal amplitudes); an
exact, invertible change of coordinates to such a mesh keeps every consumer as it is:

* each b-set grid becomes a rigid triad of three mesh nodes around it (the matrix route's
  single-grid interfaces, :func:`fem_models.io.matrix_route.triad_map`): ``u_b = R^+ t_b``;
* the modal DoF ride, three at a time, on *modal nodes* ``v_j`` placed near the b-set's centroid:
  ``v_j = q_j + u_g + theta_g x (y_j - x_g)``, ``g`` the reference grid (the clamp's or vehicle
  interface's first grid).  A rigid motion of the mesh then has ``q = 0`` exactly (the b-set moves
  rigidly and the modal nodes with it), as in the component itself, so masses, the rigid-body
  motions, gravity and the clamp are those of the component to rounding.

The alternative, the b-set and q-set as the FE system's own coordinates, would give the system a
second kind of structure without node positions, which every consumer of ``FESystem.mesh`` and
``S`` (rigid-body motion, masses, geometry, drawing, Exudyn's FE interface) would have to learn;
the mesh form needs none of that and loses nothing but the padding rule below.

``K_mesh = P^T KAA P``, ``M_mesh = P^T MAA P`` (``x = P [t; v]``).  Every b-set grid must be in an
interface patch (the clamp or vehicle interface, a gimbal, an attachment): the triads' three
deformation directions carry neither stiffness nor mass, so only a rigid patch (the project's patch
model ``"rigid"``, required) or the clamp holds them.  The modal nodes carry three modes each: a
q-set whose size is not a multiple of three loses its highest one or two modes (said in the
provenance, ``q_set``); a component is best written with 3k modes.  Clamped: the clamp grids' six
components are held (Nastran's SPC 123456 on them).

Checks: the component's (:func:`~fem_models.io.craig_bampton.check_craig_bampton`), its stiffness
positive definite with the clamp held (free: on one grid's six components, a statically determinate
support, :func:`fem_models.io.inertia.check_semidefinite`), its mass positive definite on the DoF
that move (:func:`fem_models.io.matrix_route.check_mass`), the patches' grids b-set grids, disjoint,
covering the b-set, centred on the hardware points when a hardware file is named.
"""
from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from masv.validation import ValidationError

from ..hardware import MaterialParams
from ..mesh import NodeSet, StructureMesh
from .craig_bampton import CraigBampton, check_craig_bampton, from_rows
from .gset import read_gset_bulk
from .matrix_route import TRIAD_RADIUS, bulk_mass, check_mass, claim_grids, triad_map, triad_offsets

COMPONENT = "craig-bampton"


def read_component(interface) -> tuple[CraigBampton, dict]:
    """The interface's component, read and checked: ``(cb, measured)`` (module docstring)."""
    from .nastran import read_matrices
    if "dofmap" not in interface.model:
        raise ValidationError("model.dofmap", "a Craig-Bampton component needs the rows of MAA/KAA: a USET OP2 or a "
                                              "grid,component CSV (component 0 for the q-set's scalar points)")
    mass = interface.names.get("mass:written", interface.names["mass"])
    stiff = interface.names.get("stiffness:written", interface.names["stiffness"])
    M, K = read_matrices(interface.model["matrices"], mass, stiff)
    dmap = _dof_map(interface)
    bulk = read_gset_bulk(interface.model["bulk"])
    cb = from_rows(M, K, dmap.grid, dmap.comp, bulk)
    return cb, check_craig_bampton(cb, mass.upper(), stiff.upper())


def _dof_map(interface):
    from .dofmap import read_dof_map
    path = interface.model["dofmap"]
    written = "dofmap_set:written" in interface.names          # else the a-set of a USET OP2; a CSV lists its rows
    dset = interface.names["dofmap_set"] if written else ("g" if path.suffix.lower() == ".csv" else "a")
    return read_dof_map(path, dset)


def modes_used(interface) -> int:
    """How many of the component's q-set modes the mesh carries (module docstring), from its DoF
    list alone: what a case's mode counts are checked against before any work."""
    return 3 * (int(np.sum(_dof_map(interface).comp == 0)) // 3)


def stored_component(path) -> tuple[int, int] | None:
    """``(modes used, patches)`` of a component mesh written by ``masv import`` (its provenance
    ``q_set_modes_used``), read without its matrices; None for any other ``.npz``."""
    import json
    try:
        with np.load(path, allow_pickle=False) as d:
            prov = json.loads(str(d["provenance"]))
            n_sets = int(d["set_names"].size)
    except Exception as exc:                    # zip, key or header errors: not a masv-femesh file
        raise ValidationError(str(path), f"not a readable masv-femesh file ({type(exc).__name__}: {exc})") from exc
    if "q_set_modes_used" not in prov:
        return None
    return int(prov["q_set_modes_used"]), n_sets


def _patch_grids(interface, cb: CraigBampton) -> dict:
    """{patch name: b-set grid ids}: every patch on b-set grids, disjoint, together the b-set."""
    from .assemble import _where
    bset = [int(g) for g in cb.bgrids]
    owner, out = {}, {}
    for p in interface.patches:
        where = _where(p.name, interface)
        if p.nset:
            raise ValidationError(f"{where}.nset", "a Craig-Bampton component names its b-set grids: 'grids = [...]' "
                                                   "or 'grid = N'")
        if p.weights == "area":
            raise ValidationError(f"{where}.weights", "a Craig-Bampton component has no surfaces: weights 'uniform' "
                                                      "or a list")
        bad = [g for g in p.ids if g not in bset]
        if bad:
            raise ValidationError(where, f"grid {bad[0]} is not in the component's b-set (b-set grids: {bset})")
        claim_grids(owner, p.name, p.ids, where)
        out[p.name] = [int(g) for g in p.ids]
    loose = [g for g in bset if g not in owner]
    if loose:
        raise ValidationError("interface", f"b-set grid {loose[0]} is in no patch: every b-set grid of a Craig-Bampton "
                                           "component must be the clamp (or vehicle interface), a gimbal or an "
                                           "attachment, whose rigid fitting holds it")
    return out


def _check_matrices(cb: CraigBampton, grids: dict, boundary: str, stiff: str, mass: str) -> np.ndarray:
    """Stiffness and mass definiteness (module docstring); returns the clamp's held rows."""
    from .inertia import check_semidefinite
    row = {int(g): 6 * k for k, g in enumerate(cb.bgrids)}
    fit = grids["clamp"]
    held_grids = fit if boundary == "clamped" else fit[:1]
    held = np.array([row[g] + c for g in held_grids for c in range(6)], dtype=np.int64)
    Ks, Ms = sp.csr_matrix(cb.K), sp.csr_matrix(cb.M)
    check_semidefinite(Ks, held, Ms, boundary=boundary, where=f"model.{stiff}")
    labels = np.array([(int(g), c) for g in cb.bgrids for c in range(1, 7)] + [(int(s), 0) for s in cb.qids])
    moving = np.setdiff1d(np.arange(cb.K.shape[0]), held) if boundary == "clamped" else np.arange(cb.K.shape[0])
    check_mass(Ms[moving][:, moving], labels[moving], where=f"model.{mass}")
    return held if boundary == "clamped" else np.zeros(0, np.int64)


def component_map(cb: CraigBampton, ref: int, n_used: int, radius: float) -> tuple:
    """``(P, nodes, modal_nodes)``: ``x = P [t; v]`` (module docstring), model units.  ``P`` is
    (6 nb + n_used) x (9 nb + n_used); ``nodes`` the triads (b-set order) then the modal nodes."""
    nb = cb.bgrids.size
    Rp = triad_map(radius)
    off = triad_offsets(radius)
    n_mod = n_used // 3
    c = cb.xyz.mean(axis=0)
    ang = 2 * np.pi * np.arange(n_mod) / max(n_mod, 1)
    y = c + 0.5 * radius * np.column_stack([np.cos(ang), np.sin(ang), np.zeros(n_mod)]) + [0.0, 0.0, radius]
    nodes = np.vstack([(cb.xyz[:, None, :] + off[None]).reshape(-1, 3), y.reshape(-1, 3)])
    P = np.zeros((6 * nb + n_used, 9 * nb + n_used))
    for k in range(nb):
        P[6 * k:6 * k + 6, 9 * k:9 * k + 9] = Rp
    k0 = int(np.flatnonzero(cb.bgrids == ref)[0])
    for j in range(n_mod):
        d = y[j] - cb.xyz[k0]
        rigid = np.hstack([np.eye(3), -np.array([[0, -d[2], d[1]], [d[2], 0, -d[0]], [-d[1], d[0], 0]])]) @ Rp
        for a in range(3):
            r = 6 * nb + 3 * j + a
            P[r, 9 * nb + 3 * j + a] = 1.0
            P[r, 9 * k0:9 * k0 + 9] -= rigid[a]
    return P, nodes, n_mod


def cb_mesh(interface, hardware=None, provenance: dict | None = None) -> StructureMesh:
    """Read, check and map a Craig-Bampton component (module docstring)."""
    cb, out = read_component(interface)
    mass = interface.names.get("mass:written", interface.names["mass"]).upper()
    stiff = interface.names.get("stiffness:written", interface.names["stiffness"]).upper()
    grids = _patch_grids(interface, cb)
    _check_matrices(cb, grids, interface.boundary, stiff, mass)
    u = interface.units
    nb, nq = cb.bgrids.size, cb.qids.size
    n_used = 3 * (nq // 3)
    order = np.argsort(np.diag(cb.K)[6 * nb:], kind="stable")[:n_used] + 6 * nb if nq else np.zeros(0, int)
    rows = np.concatenate([np.arange(6 * nb), order]).astype(np.int64)
    Kc, Mc = cb.K[np.ix_(rows, rows)], cb.M[np.ix_(rows, rows)]
    size = max(np.ptp(cb.xyz, axis=0).max(), 1e-300)
    radius = TRIAD_RADIUS * size
    ref = grids["clamp"][0]
    P, nodes, n_mod = component_map(cb, ref, n_used, radius)
    Km = sp.csr_matrix(0.5 * (P.T @ Kc @ P + (P.T @ Kc @ P).T) * u.f_K)
    Mm = sp.csr_matrix(0.5 * (P.T @ Mc @ P + (P.T @ Mc @ P).T) * u.f_m)
    nodes = nodes * u.f_L
    pos = {int(g): k for k, g in enumerate(cb.bgrids)}
    weights = {p.name: (np.ones(len(p.ids)) if p.weights == "uniform" else np.asarray(p.weights, float))
               for p in interface.patches}
    node_sets = {}
    for name, gl in grids.items():
        idx = np.concatenate([3 * pos[g] + np.arange(3) for g in gl])
        w = np.repeat(weights[name], 3)
        o = np.argsort(idx)
        node_sets[name] = NodeSet(name, idx[o], w[o] / w.sum())
    trigs = np.arange(3 * nb, dtype=np.int64).reshape(nb, 3)
    elements = {"Tri3": trigs}
    if n_mod:
        elements["Bar2"] = np.array([[3 * k, 3 * nb + (k % n_mod)] for k in range(nb)], dtype=np.int64)
    fq = out.get("q_frequencies_hz", np.zeros(0))
    prov = {"importer": "fem_models.io (nastran, Craig-Bampton component)", "units": u.describe(),
            "interface": interface.source, "n_nodes": f"{nodes.shape[0]}", "n_dofs": f"{nodes.size}",
            "boundary": interface.boundary,
            "craig_bampton": f"{mass}/{stiff}: b-set {nb} grids ({6 * nb} DoF), q-set {nq} modes, mass "
                             f"{out['mass'] * u.f_m:.6g} kg, rigid-body residual {out['rigid_residual']:.1e}",
            "q_set": (f"{n_used} of {nq} modes used ({n_mod} modal nodes of three), up to "
                      f"{np.sort(fq)[n_used - 1]:.6g} Hz" if n_used else f"none of {nq} modes used")
                     + (f"; the highest {nq - n_used} dropped (the q-set is used in threes)" if nq > n_used else ""),
            "q_set_modes_used": f"{n_used}",
            "single_grid_interfaces": ", ".join(f"{n}: grid{'s' if len(g) > 1 else ''} {', '.join(map(str, g))} "
                                                f"(triad radius {radius * u.f_L:.4g} m)" for n, g in grids.items())}
    m_bulk = bulk_mass(interface.model["bulk"])
    if m_bulk:                         # the full deck's bulk data: its mass; b-set grids alone: none
        prov["bulk_mass_kg"] = repr(float(m_bulk * u.f_m))
    prov.update(provenance or {})
    mesh = StructureMesh(nodes=nodes, M=Mm, K=Km, elements=elements, surface_trigs=trigs, node_sets=node_sets,
                         material=MaterialParams(), provenance=prov)
    if hardware is not None:
        from .gset_mesh import _check_points
        _check_points(mesh, hardware)
    return mesh
