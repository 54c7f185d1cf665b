"""Thrust-structure generators: OCC geometry (netgen.occ), Netgen Tet10 mesh, NGSolve assembly.

Every generator returns an unconstrained :class:`~fem_models.mesh.StructureMesh` with 3-DoF
nodes, quadratic tetrahedra (Tet10, ``mesh.ngmesh.SecondOrder()``, nodal P2 space
``ngs.NodalFESpace(mesh, order=2)**3`` exactly as ``exudyn.FEM.FEMinterface.ImportMeshFromNGsolve``
with ``meshOrder=2``) and the DoF order of Exudyn (x0, y0, z0, x1, ...).

Interfaces are named planar rectangular faces of the geometry:

* ``"clamp"``: the test-stand boundary (Dirichlet on its nodes);
* ``"gimbal:<engine>"``: the structure-side gimbal pad, its area-weighted node centroid IS the
  gimbal point;
* ``"attach:<actuator>"``: the actuator structure-side pad, centroid IS ``structure_point``.

Node weights are area weights from the flat split of the 6-node boundary triangles (each
sub-triangle gives a third of its area to each corner), as Exudyn's
``GetNodeWeightsFromSurfaceAreas`` computes them.  For a planar face tiled exactly by the
triangles the weighted centroid is the face's area centroid to rounding; the generators check it
against the hardware point to 1e-9 m ("attach point off the structure" otherwise).

Generators (``GENERATORS[name](hardware, maxh, material, **params)``):

``cantilever_box``
    A clamped solid beam (the V3 yardstick), see :func:`cantilever_box`.
``single_engine``
    One engine: a square thrust post (gimbal pad = its bottom face) clamped at its top face to the
    stand, with one horizontal cantilever arm per actuator carrying the actuator pad under its tip.
``core_stage``
    Four engines in the SLS square pattern.  Each engine has the post-and-arms mount of
    ``single_engine``; the posts hang from two thrust beams along x (one per engine row) whose ends
    run into an upper ring; the ring's top face is the clamp (B-2 test-stand interface).

The arm depth sets the actuator load stiffness (cantilever bending, ``3 E I / L^3``); the default
parameters in ``fem_models/configs/*.toml`` are calibrated so that with the reference actuator the
ambient load resonance lies near 9.5 Hz (see STATUS / the config files).
"""
from __future__ import annotations

import math
from typing import NamedTuple
import time

import numpy as np
import scipy.sparse as sp

from masv.validation import ValidationError, check_keys, positive

from .hardware import GENERATOR_PARAMETERS, Hardware, MaterialParams
from .mesh import NodeSet, StructureMesh

# netgen Tet10 point order: corners, mid (0,1), (0,2), (0,3), (1,2), (1,3), (2,3);
# Exudyn / Abaqus C3D10: corners, mid (0,1), (1,2), (2,0), (0,3), (1,3), (2,3)
_NETGEN_TO_EXUDYN_TET10 = np.array([0, 1, 2, 3, 4, 7, 5, 6, 8, 9])
CENTROID_TOL = 1e-9  # m


# -- meshing and assembly -------------------------------------------------------------------

def mesh_occ_shape(shape, maxh: float, material: MaterialParams, points: dict | None = None,
                   *, grading: float = 0.3, provenance: dict | None = None, progress=None) -> StructureMesh:
    """Mesh an OCC shape (netgen) with Tet10, assemble M and K (NGSolve), collect named faces.

    Parameters
    ----------
    shape : netgen.occ shape
        Solid whose faces named ``"clamp"``, ``"gimbal:*"``, ``"attach:*"`` become node sets.
    maxh : float
        Maximum element size, m.
    material : MaterialParams
    points : dict name -> (3,) or None
        Expected centroid of each named face (the hardware point); checked to ``CENTROID_TOL``.
    """
    import ngsolve as ngs
    from netgen.occ import OCCGeometry

    maxh = positive("structure.maxh", maxh)
    if not isinstance(material, MaterialParams):
        raise ValidationError("structure.material", "expected MaterialParams")
    t0 = time.perf_counter()
    if progress:
        progress(f"netgen: meshing with maxh = {maxh} m")
    ngmesh = OCCGeometry(shape).GenerateMesh(maxh=maxh, grading=grading)
    mesh = ngs.Mesh(ngmesh)
    mesh.ngmesh.SecondOrder()
    t_mesh = time.perf_counter() - t0
    fes = ngs.NodalFESpace(mesh, order=2) ** 3
    P = np.array([list(p) for p in mesh.ngmesh.Points()], dtype=float)
    n = P.shape[0]
    if fes.ndof != 3 * n:
        raise RuntimeError(f"NodalFESpace has {fes.ndof} DoF, expected 3 x {n} points")
    # the nodal P2 DoF i of each component is point i: check by interpolating the coordinates
    gf = ngs.GridFunction(fes)
    gf.Set(ngs.CF((ngs.x, ngs.y, ngs.z)))
    err = np.max(np.abs(gf.vec.FV().NumPy().reshape(3, -1).T - P))
    if err > 1e-9 * max(1.0, np.max(np.abs(P))):
        raise RuntimeError(f"NGSolve DoF order differs from the netgen point order (error {err:.2e} m)")
    if progress:
        progress(f"NGSolve: assembling M and K ({3 * n} DoF)")
    E, nu, rho = material.E, material.nu, material.rho
    mu = E / (2 * (1 + nu))
    lam = E * nu / ((1 + nu) * (1 - 2 * nu))
    u, v = fes.TnT()
    eps_u, eps_v = ngs.Sym(ngs.Grad(u)), ngs.Sym(ngs.Grad(v))
    bfK = ngs.BilinearForm(fes)
    bfK += ngs.InnerProduct(2 * mu * eps_u + lam * ngs.Trace(eps_u) * ngs.Id(3), eps_v) * ngs.dx
    bfM = ngs.BilinearForm(fes)
    bfM += rho * u * v * ngs.dx
    with ngs.TaskManager():
        bfK.Assemble()
        bfM.Assemble()
    # NGSolve's component-blocked order (x0..xn, y0.., z0..) -> interleaved (x0, y0, z0, x1, ...)
    perm = (np.arange(3)[None, :] * n + np.arange(n)[:, None]).ravel()
    K = sp.csr_matrix(bfK.mat.CSR(), copy=True)[perm][:, perm]
    M = sp.csr_matrix(bfM.mat.CSR(), copy=True)[perm][:, perm]
    K = (0.5 * (K + K.T)).tocsr()
    M = (0.5 * (M + M.T)).tocsr()
    t_asm = time.perf_counter() - t0 - t_mesh

    tets = np.array([[p.nr - 1 for p in el.points] for el in mesh.ngmesh.Elements3D()], dtype=np.int64)
    if tets.ndim != 2 or tets.shape[1] != 10:
        raise RuntimeError(f"expected Tet10 elements, got shape {tets.shape}")
    tets = tets[:, _NETGEN_TO_EXUDYN_TET10]
    bnames = list(mesh.GetBoundaries())
    trig6, bc = [], []
    for el in mesh.ngmesh.Elements2D():
        trig6.append([p.nr - 1 for p in el.points])
        bc.append(bnames[el.index - 1] if el.index > 0 else "")
    trig6 = np.array(trig6, dtype=np.int64)  # corners 0, 1, 2, mids (1,2), (2,0), (0,1)
    bc = np.array(bc)
    w0, w1, w2, m12, m20, m01 = (trig6[:, i] for i in range(6))
    flat = np.stack([np.column_stack([w0, m01, m20]), np.column_stack([m01, w1, m12]),
                     np.column_stack([m01, m12, m20]), np.column_stack([m20, m12, w2])], axis=1)
    surface = flat.reshape(-1, 3)
    face_of = np.repeat(bc, 4)

    node_sets = {}
    wanted = sorted({b for b in bnames if b == "clamp" or b.startswith(("gimbal:", "attach:"))})
    for name in wanted:
        trigs = surface[face_of == name]
        a = P[trigs[:, 1]] - P[trigs[:, 0]]
        b = P[trigs[:, 2]] - P[trigs[:, 0]]
        area = 0.5 * np.linalg.norm(np.cross(a, b), axis=1)
        w = np.zeros(n)
        np.add.at(w, trigs.ravel(), np.repeat(area / 3.0, 3))
        nodes = np.flatnonzero(w > 0)
        node_sets[name] = NodeSet(name, nodes, w[nodes] / w[nodes].sum())
    check_node_sets(node_sets, P, points or {})
    prov = {"mesher": "netgen.occ", "element": "Tet10 (nodal P2, SecondOrder)", "maxh": f"{maxh}",
            "assembly": "NGSolve BilinearForm (isotropic linear elasticity)",
            "n_nodes": f"{n}", "n_dofs": f"{3 * n}", "n_elements": f"{tets.shape[0]}",
            "t_mesh_s": f"{t_mesh:.3f}", "t_assembly_s": f"{t_asm:.3f}"}
    prov.update(provenance or {})
    if progress:
        progress(f"mesh: {n} nodes, {tets.shape[0]} Tet10, {3 * n} DoF in {time.perf_counter() - t0:.1f} s")
    return StructureMesh(nodes=P, M=M, K=K, elements={"Tet10": tets}, surface_trigs=surface,
                         node_sets=node_sets, material=material, provenance=prov)


def check_node_sets(node_sets: dict, nodes: np.ndarray, points: dict) -> None:
    """Patches present, disjoint, non-collinear, centred on their hardware points."""
    for name, x in points.items():
        if name not in node_sets:
            raise ValidationError(f"node_sets[{name}]", "missing patch: no face of the structure carries this name")
    seen = {}
    for name, ns in node_sets.items():
        for i in ns.nodes:
            if i in seen:
                raise ValidationError(f"node_sets[{name}]", f"overlapping patches: node {int(i)} is also in {seen[i]!r}")
        seen.update({int(i): name for i in ns.nodes})
        d = nodes[ns.nodes] - ns.centroid(nodes)
        A = (ns.weights * np.sum(d * d, axis=1)).sum() * np.eye(3) - (ns.weights[:, None] * d).T @ d
        ev = np.linalg.eigvalsh(A)
        if ns.nodes.size < 3 or ev.min() <= 1e-10 * max(ev.max(), 1e-300):
            raise ValidationError(f"node_sets[{name}]", "collinear patch: needs >= 3 non-collinear nodes for a rotation")
    for name, x in points.items():
        c = node_sets[name].centroid(nodes)
        off = float(np.linalg.norm(c - np.asarray(x, float)))
        if off > CENTROID_TOL:
            raise ValidationError(f"node_sets[{name}]",
                                  f"attach point off the structure: patch centroid {c} is {off:.3e} m from the hardware point {np.asarray(x)}")


# -- geometry building blocks ------------------------------------------------------------------

def _box(lo, hi):
    from netgen.occ import Box, Pnt
    return Box(Pnt(*map(float, lo)), Pnt(*map(float, hi)))


def _pad(center, size: float, thickness: float, name: str):
    """A square pad of side ``size`` whose bottom face (named) is centred at ``center``."""
    from netgen.occ import Z
    c = np.asarray(center, float)
    h = 0.5 * size
    pad = _box(c + [-h, -h, 0.0], c + [h, h, thickness])
    pad.faces.Min(Z).name = name
    return pad


def _engine_mount(G, actuators, *, post_half: float, post_top: float, arm_width: float,
                  arm_depth: float, pad_size: float, pad_thickness: float, gimbal_name: str):
    """Thrust post (bottom face = gimbal pad at G) with one cantilever arm + pad per actuator.

    ``actuators``: list of (name, a).  Arms are horizontal, along the axis (x or y) of the
    horizontal offset of ``a`` from ``G``; the pad's bottom face is centred at ``a``.
    """
    from netgen.occ import Z
    G = np.asarray(G, float)
    post = _box(G + [-post_half, -post_half, 0.0], G + [post_half, post_half, post_top - G[2]])
    post.faces.Min(Z).name = gimbal_name
    parts = [post]
    for name, a in actuators:
        a = np.asarray(a, float)
        d = a - G
        k = int(np.argmax(np.abs(d[:2])))
        if abs(d[1 - k]) > 1e-12 or abs(d[k]) <= post_half + 0.5 * pad_size:
            raise ValidationError(f"actuators[{name}].structure_point",
                                  "attach point off the structure: the generator needs the actuator structure point "
                                  "offset from the gimbal along x or y, outside the thrust post")
        if not (pad_thickness < d[2] and a[2] + pad_thickness + arm_depth < post_top):
            raise ValidationError(f"actuators[{name}].structure_point",
                                  f"attach point off the structure: height {a[2]} m must lie between the gimbal "
                                  f"and the top of the thrust post minus the arm depth")
        s = math.copysign(1.0, d[k])
        lo, hi = G.copy(), G.copy()
        far = d[k] + s * 0.5 * pad_size + s * 0.02
        lo[k], hi[k] = min(0.0, far) + G[k], max(0.0, far) + G[k]
        j = 1 - k
        lo[j], hi[j] = G[j] - 0.5 * arm_width, G[j] + 0.5 * arm_width
        lo[2], hi[2] = a[2] + pad_thickness, a[2] + pad_thickness + arm_depth
        parts.append(_box(lo, hi))
        parts.append(_pad(a, pad_size, pad_thickness, f"attach:{name}"))
    return parts


def _fuse(parts):
    shape = parts[0]
    for p in parts[1:]:
        shape = shape + p
    return shape


def _material(material) -> MaterialParams:
    if material is None:
        return MaterialParams()
    if isinstance(material, dict):
        return MaterialParams(**material)
    if not isinstance(material, MaterialParams):
        raise ValidationError("structure.material", "expected MaterialParams")
    return material


def _check_params(name: str, params: dict, defaults: dict) -> dict:
    check_keys(f"structure.params ({name})", params, defaults)
    out = dict(defaults, **params)
    for k, v in out.items():
        out[k] = positive(f"structure.params.{k}", v)
    return out


def _hardware_points(hardware: Hardware) -> tuple[dict, dict]:
    by_engine = {e.name: [] for e in hardware.engines}
    for a in hardware.actuators:
        by_engine[a.engine].append((a.name, a.structure_point))
    points = {f"gimbal:{e.name}": e.gimbal for e in hardware.engines}
    points.update({f"attach:{a.name}": a.structure_point for a in hardware.actuators})
    return by_engine, points


# -- generators -----------------------------------------------------------------------------

def cantilever_box(length: float, width: float, height: float, E: float, nu: float, rho: float,
                   maxh: float, *, progress=None) -> StructureMesh:
    """Solid beam ``[0, length] x [-width/2, width/2] x [-height/2, height/2]`` clamped at x = 0.

    The V3 yardstick: Euler-Bernoulli cantilever ``omega_1 = 1.8751^2 sqrt(E I / (rho A L^4))``.
    """
    from netgen.occ import X
    for k, v in dict(length=length, width=width, height=height, maxh=maxh).items():
        positive(f"cantilever_box.{k}", v)
    material = MaterialParams(E=E, nu=nu, rho=rho)
    shape = _box([0.0, -width / 2, -height / 2], [length, width / 2, height / 2])
    shape.faces.Min(X).name = "clamp"
    return mesh_occ_shape(shape, maxh, material, {}, progress=progress,
                          provenance={"generator": "cantilever_box", "length": f"{length}",
                                      "width": f"{width}", "height": f"{height}"})


def _cantilever_generator(hardware, maxh, material=None, *, progress=None, **params):
    p = _check_params("cantilever_box", params, GENERATOR_PARAMETERS["cantilever_box"])
    m = _material(material)
    return cantilever_box(p["length"], p["width"], p["height"], m.E, m.nu, m.rho, maxh, progress=progress)


SINGLE_ENGINE_DEFAULTS = GENERATOR_PARAMETERS["single_engine"]


def single_engine(hardware: Hardware, maxh: float, material=None, *, progress=None, **params) -> StructureMesh:
    """One engine mount clamped to the stand at the top of its thrust post (see module docstring).

    Parameters (m): ``post_half`` (half side of the square post), ``post_top`` (height of the
    clamp face), ``arm_width``, ``arm_depth`` (vertical depth of the actuator arms: the load
    stiffness knob), ``pad_size``, ``pad_thickness``.
    """
    p = _check_params("single_engine", params, SINGLE_ENGINE_DEFAULTS)
    if len(hardware.engines) != 1:
        raise ValidationError("engines", f"single_engine expects exactly one engine, got {len(hardware.engines)}")
    from netgen.occ import Z
    by_engine, points = _hardware_points(hardware)
    e = hardware.engines[0]
    parts = _engine_mount(e.gimbal, by_engine[e.name], post_half=p["post_half"], post_top=e.gimbal[2] + p["post_top"],
                          arm_width=p["arm_width"], arm_depth=p["arm_depth"], pad_size=p["pad_size"],
                          pad_thickness=p["pad_thickness"], gimbal_name=f"gimbal:{e.name}")
    parts[0].faces.Max(Z).name = "clamp"
    shape = _fuse(parts)
    return mesh_occ_shape(shape, maxh, _material(material), points, progress=progress, grading=p["grading"],
                          provenance={"generator": "single_engine", "hardware": hardware.name,
                                      **{k: f"{v}" for k, v in p.items()}})


CORE_STAGE_DEFAULTS = GENERATOR_PARAMETERS["core_stage"]


def core_stage(hardware: Hardware, maxh: float, material=None, *, progress=None, **params) -> StructureMesh:
    """Four engines under two thrust beams and an upper ring clamped on its top face (B-2 stand).

    The engines' gimbals must lie in a horizontal plane on two rows ``y = +-s`` (the SLS square
    pattern).  Each engine has the post-and-arms mount of :func:`single_engine` (post from the
    gimbal up to ``post_top`` above it); the posts hang from the beam of their row (width
    ``beam_width``, depth ``beam_depth``, along x), whose ends run ``ring_overlap`` into an upper
    ring (inner radius ``ring_inner``, radial width ``ring_width``, height ``ring_height``) whose
    bottom is level with the beams' top minus ``ring_overlap``.  The ring's top face is the clamp.
    ``grading`` (netgen mesh grading, default 0.5) keeps the default mesh near 15k DoF.
    """
    p = _check_params("core_stage", params, CORE_STAGE_DEFAULTS)
    from netgen.occ import Axes, Cylinder, Pnt, Z, gp_Dir
    by_engine, points = _hardware_points(hardware)
    G = np.array([e.gimbal for e in hardware.engines])
    z0 = G[0, 2]
    if np.any(np.abs(G[:, 2] - z0) > 1e-12):
        raise ValidationError("engines.gimbal", "core_stage expects all gimbals at the same height")
    rows = sorted({round(float(y), 9) for y in G[:, 1]})
    if len(rows) != 2:
        raise ValidationError("engines.gimbal", f"core_stage expects the gimbals on two rows y = +-s, got rows {rows}")
    parts = []
    beam_bottom = z0 + p["post_top"]
    beam_top = beam_bottom + p["beam_depth"]
    R_out = p["ring_inner"] + p["ring_width"]
    R_mid = p["ring_inner"] + 0.5 * p["ring_width"]
    for y in rows:
        if abs(y) + 0.5 * p["beam_width"] >= p["ring_inner"]:
            raise ValidationError("engines.gimbal", "engine row outside the ring")
        xe = math.sqrt(R_mid**2 - y**2)
        parts.append(_box([-xe, y - 0.5 * p["beam_width"], beam_bottom], [xe, y + 0.5 * p["beam_width"], beam_top]))
    for e in hardware.engines:  # arms may pass under the ring: it sits above the beams' lower part
        parts += _engine_mount(e.gimbal, by_engine[e.name], post_half=p["post_half"], post_top=beam_bottom + 0.5 * p["beam_depth"],
                               arm_width=p["arm_width"], arm_depth=p["arm_depth"], pad_size=p["pad_size"],
                               pad_thickness=p["pad_thickness"], gimbal_name=f"gimbal:{e.name}")
    ring_bottom = beam_top - p["ring_overlap"]
    axes = Axes(Pnt(0.0, 0.0, ring_bottom), gp_Dir(0, 0, 1))
    ring = Cylinder(axes, R_out, p["ring_height"]) - Cylinder(axes, p["ring_inner"], p["ring_height"])
    ring.faces.Max(Z).name = "clamp"
    parts.append(ring)
    shape = _fuse(parts)
    return mesh_occ_shape(shape, maxh, _material(material), points, progress=progress, grading=p["grading"],
                          provenance={"generator": "core_stage", "hardware": hardware.name,
                                      **{k: f"{v}" for k, v in p.items()}})


GENERATORS = {
    "cantilever_box": _cantilever_generator,
    "single_engine": single_engine,
    "core_stage": core_stage,
}


def build_structure(hardware: Hardware, *, maxh: float | None = None, progress=None) -> StructureMesh:
    """Mesh the structure of ``hardware`` with its ``StructureSpec`` (``maxh`` overrides the spec)."""
    spec = hardware.structure
    if spec is None:
        raise ValidationError("structure", f"hardware {hardware.name!r} has no [structure] table")
    if spec.generator not in GENERATORS:
        raise ValidationError("structure.generator", f"unknown generator {spec.generator!r}; known: {sorted(GENERATORS)}")
    return GENERATORS[spec.generator](hardware, spec.maxh if maxh is None else maxh, spec.material,
                                      progress=progress, **spec.params)


# -- cheap size estimate (preflight) ---------------------------------------------------------

class MeshEstimate(NamedTuple):
    """Estimated size of a structure mesh: nodes, FE DoFs (3 per node) and bytes (see :func:`estimate_mesh`)."""

    n_nodes: int
    n_dofs: int
    bytes: int


#: Calibration of :func:`estimate_mesh` (least squares on the relative error over the embedded
#: meshes single-engine maxh 0.1/0.2/0.07 m and core-stage 0.3/0.45 m, netgen 6.2 Tet10).
ESTIMATE_PER_VOLUME = 7.18      # nodes per (h_eff^3) of part volume
ESTIMATE_PER_AREA = 1.66        # nodes per (h_eff^2) of part surface
ESTIMATE_PER_PART = 55.9        # nodes per geometric part (box, pad, ring)
ESTIMATE_NNZ_PER_DOF = 70.0     # stiffness-matrix nonzeros per DoF (Tet10, measured 65-72)


def _box_part(a: float, b: float, c: float) -> tuple[float, float, float]:
    return a * b * c, 2.0 * (a * b + b * c + a * c), min(a, b, c)


def structure_parts(hardware: Hardware) -> list[tuple[float, float, float]]:
    """The generator's geometric parts as ``(volume m^3, surface m^2, smallest dimension m)``,
    computed from the generator parameters and the hardware points without building any geometry
    (overlaps of fused parts are ignored: a few percent of the volume)."""
    spec = hardware.structure
    if spec is None:
        raise ValidationError("structure", f"hardware {hardware.name!r} has no [structure] table")
    p = spec.generator_params()
    if spec.generator == "cantilever_box":
        return [_box_part(p["length"], p["width"], p["height"])]
    out = []
    by_engine, _ = _hardware_points(hardware)

    def mount(G, acts, post_height):
        out.append(_box_part(2 * p["post_half"], 2 * p["post_half"], post_height))
        for _, a in acts:
            reach = float(np.max(np.abs((np.asarray(a) - G)[:2]))) + 0.5 * p["pad_size"] + 0.02
            out.append(_box_part(reach, p["arm_width"], p["arm_depth"]))
            out.append(_box_part(p["pad_size"], p["pad_size"], p["pad_thickness"]))

    if spec.generator == "single_engine":
        e = hardware.engines[0]
        mount(e.gimbal, by_engine[e.name], p["post_top"])
        return out
    R_in, R_out = p["ring_inner"], p["ring_inner"] + p["ring_width"]
    R_mid = 0.5 * (R_in + R_out)
    for y in sorted({round(float(e.gimbal[1]), 9) for e in hardware.engines}):
        out.append(_box_part(2 * math.sqrt(max(R_mid**2 - y**2, 0.0)), p["beam_width"], p["beam_depth"]))
    for e in hardware.engines:
        mount(e.gimbal, by_engine[e.name], p["post_top"] + 0.5 * p["beam_depth"])
    h = p["ring_height"]
    out.append((math.pi * (R_out**2 - R_in**2) * h,
                2 * math.pi * (R_out**2 - R_in**2) + 2 * math.pi * (R_out + R_in) * h, min(p["ring_width"], h)))
    return out


def estimate_mesh(hardware: Hardware, maxh: float | None = None) -> MeshEstimate:
    """Cheap estimate of the Tet10 mesh size for ``maxh`` (default the structure's), no meshing.

    Each part of the generator (:func:`structure_parts`) is meshed by netgen with elements of
    about ``h = min(maxh, smallest dimension)``; the node count is modelled as
    ``n = ESTIMATE_PER_VOLUME sum V/h^3 + ESTIMATE_PER_AREA sum A/h^2 + ESTIMATE_PER_PART n_parts``.
    Calibration: fitted to the five meshes named at ``ESTIMATE_PER_VOLUME`` (relative errors
    -5 % to +8 %); on held-out single-engine meshes the error is -4 % (maxh 0.15 m) and -28 %
    (0.3 m, where netgen's count is not monotone in maxh).  Take it as good to a factor 1.5.

    ``bytes`` counts K and M in CSR (12 bytes per nonzero, ``ESTIMATE_NNZ_PER_DOF`` per DoF) and
    the sparse LU of the shift-invert eigensolve, whose fill over ``nnz(K)`` was measured 3.7 at
    2.7k DoF and 9.2 at 11.8k DoF (single-engine) and is modelled as ``3.7 (n_dofs / 2700)^0.62``
    (at least 3.7).  It leaves out the eigenvector storage (``8 n_dofs n_modes`` bytes).
    """
    spec = hardware.structure
    if spec is None:
        raise ValidationError("structure", f"hardware {hardware.name!r} has no [structure] table")
    maxh = positive("maxh", spec.maxh if maxh is None else maxh)
    parts = structure_parts(hardware)
    n = ESTIMATE_PER_PART * len(parts)
    for V, A, t in parts:
        h = min(maxh, t)
        n += ESTIMATE_PER_VOLUME * V / h**3 + ESTIMATE_PER_AREA * A / h**2
    n_nodes = int(math.ceil(n))
    n_dofs = 3 * n_nodes
    nnz = ESTIMATE_NNZ_PER_DOF * n_dofs
    fill = max(3.7, 3.7 * (n_dofs / 2700.0) ** 0.62)
    return MeshEstimate(n_nodes, n_dofs, int(12 * nnz * (2 + fill)))
