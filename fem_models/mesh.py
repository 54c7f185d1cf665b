"""The finite element mesh handed both to the modal analysis and to Exudyn (SPEC 6.1, 6.5).

A :class:`StructureMesh` holds an UNCONSTRAINED solid model with 3-DoF position nodes:

* ``nodes`` (n, 3), m;
* ``M``, ``K``: scipy CSR (3n x 3n), DoF order ``x0, y0, z0, x1, ...`` (Exudyn's order);
  the test-stand clamp is applied by node set ("clamp"), never eliminated;
* ``elements``: e.g. ``{"Tet10": (ne, 10) int}`` with Exudyn's (Abaqus C3D10) node order: corners
  0-3, then the mid nodes of edges 0-1, 1-2, 2-0, 0-3, 1-3, 2-3;
* ``surface_trigs`` (nt, 3): the boundary as flat 3-node triangles (each 6-node face split in four),
  used for drawing and for area weights;
* ``node_sets``: named :class:`NodeSet` with area weights summing to 1.  Names: ``"clamp"``,
  ``"gimbal:<engine>"``, ``"attach:<actuator>"``;
* ``material``, ``provenance``.

File format ``masv-femesh`` version 1 (``.npz``, written atomically, arrays only, no pickles):

=====================  ==============================================================
key                    content
=====================  ==============================================================
format_name, version   ``"masv-femesh"``, 1
units                  JSON {field: unit}
nodes                  (n, 3) float, m
M_data/indices/indptr  CSR of the mass matrix, kg
K_data/indices/indptr  CSR of the stiffness matrix, N/m
element_types          names, e.g. ["Tet10"]; ``element:<type>`` (ne, k) int
surface_trigs          (nt, 3) int
set_names              (s,) str; ``set_offsets`` (s+1,) int into ``set_nodes``/``set_weights``
material               [E (Pa), nu, rho (kg/m^3)]
provenance             JSON {str: str}
=====================  ==============================================================
"""
from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import scipy.sparse as sp

from masv.files import atomic_path, read_npz
from masv.validation import ValidationError

from .hardware import MaterialParams

FORMAT_NAME = "masv-femesh"
FORMAT_VERSION = 1
UNITS = {"nodes": "m", "M": "kg", "K": "N/m", "material.E": "Pa", "material.rho": "kg/m^3",
         "set_weights": "1 (area fractions)"}
NODES_PER_ELEMENT = {"Tet4": 4, "Tet10": 10, "Hex8": 8, "Hex20": 20, "Quad4": 4, "Tri3": 3, "Bar2": 2}


@dataclass(frozen=True)
class NodeSet:
    """A named set of mesh nodes with weights (area fractions) summing to 1.

    Parameters
    ----------
    name : str
    nodes : int array (k,)
        Distinct 0-based node numbers.
    weights : float array (k,)
        Positive weights, ``sum = 1``.
    """

    name: str
    nodes: np.ndarray
    weights: np.ndarray

    def __post_init__(self):
        w = f"node_sets[{self.name}]"
        if not isinstance(self.name, str) or not self.name:
            raise ValidationError("node_sets.name", f"expected a non-empty string, got {self.name!r}")
        nodes = np.asarray(self.nodes)
        if nodes.ndim != 1 or nodes.size == 0 or not np.issubdtype(nodes.dtype, np.integer):
            raise ValidationError(f"{w}.nodes", f"expected a non-empty 1-D integer array, got shape {nodes.shape} dtype {nodes.dtype}")
        if np.unique(nodes).size != nodes.size:
            raise ValidationError(f"{w}.nodes", "contains duplicate node numbers")
        if nodes.min() < 0:
            raise ValidationError(f"{w}.nodes", "contains negative node numbers")
        weights = np.asarray(self.weights, dtype=float)
        if weights.shape != nodes.shape:
            raise ValidationError(f"{w}.weights", f"expected shape {nodes.shape}, got {weights.shape}")
        if not np.all(np.isfinite(weights)) or np.any(weights <= 0):
            raise ValidationError(f"{w}.weights", "expected finite positive weights")
        if abs(weights.sum() - 1.0) > 1e-9:
            raise ValidationError(f"{w}.weights", f"expected weights summing to 1, sum is {weights.sum():.12g}")
        nodes = nodes.astype(np.int64)
        nodes.setflags(write=False)
        weights = weights.copy()
        weights.setflags(write=False)
        object.__setattr__(self, "nodes", nodes)
        object.__setattr__(self, "weights", weights)

    def centroid(self, points: np.ndarray) -> np.ndarray:
        """Weighted centroid ``sum w_i x_i`` of the set on the node array ``points`` (n, 3)."""
        return self.weights @ points[self.nodes]


def _check_csr(name: str, A, n: int) -> sp.csr_matrix:
    if not sp.issparse(A):
        raise ValidationError(name, f"expected a scipy sparse matrix, got {type(A).__name__}")
    A = sp.csr_matrix(A, dtype=float)
    if A.shape != (n, n):
        raise ValidationError(name, f"expected shape ({n}, {n}) (3 DoF per node), got {A.shape}")
    if not np.all(np.isfinite(A.data)):
        raise ValidationError(name, "contains NaN or infinite values")
    scale = np.max(np.abs(A.data)) if A.nnz else 0.0
    if scale == 0:
        raise ValidationError(name, "is zero")
    asym = abs(A - A.T)
    if asym.nnz and asym.max() > 1e-10 * scale:
        raise ValidationError(name, f"expected a symmetric matrix, max |A - A^T| = {asym.max():.3e} (scale {scale:.3e})")
    d = A.diagonal()
    if np.any(d <= 0):
        raise ValidationError(name, f"expected a positive diagonal, {int(np.sum(d <= 0))} entries are <= 0 (first at DoF {int(np.argmax(d <= 0))})")
    A.sort_indices()
    return A


@dataclass(frozen=True)
class StructureMesh:
    """Solid FE model of the thrust structure (unconstrained), see the module docstring."""

    nodes: np.ndarray
    M: sp.csr_matrix
    K: sp.csr_matrix
    elements: dict
    surface_trigs: np.ndarray
    node_sets: dict
    material: MaterialParams = field(default_factory=MaterialParams)
    provenance: dict = field(default_factory=dict)

    def __post_init__(self):
        nodes = np.array(self.nodes, dtype=float)
        if nodes.ndim != 2 or nodes.shape[1] != 3 or nodes.shape[0] == 0:
            raise ValidationError("nodes", f"expected shape (n, 3), got {nodes.shape}")
        if not np.all(np.isfinite(nodes)):
            raise ValidationError("nodes", "contains NaN or infinite values")
        nodes.setflags(write=False)
        object.__setattr__(self, "nodes", nodes)
        n = nodes.shape[0]
        object.__setattr__(self, "M", _check_csr("M", self.M, 3 * n))
        object.__setattr__(self, "K", _check_csr("K", self.K, 3 * n))
        if not isinstance(self.elements, dict) or not self.elements:
            raise ValidationError("elements", "expected a non-empty dict {type: connectivity}")
        elements = {}
        for typ, conn in self.elements.items():
            if typ not in NODES_PER_ELEMENT:
                raise ValidationError("elements", f"unknown element type {typ!r}; known: {sorted(NODES_PER_ELEMENT)}")
            conn = np.asarray(conn)
            k = NODES_PER_ELEMENT[typ]
            if conn.ndim != 2 or conn.shape[1] != k or not np.issubdtype(conn.dtype, np.integer):
                raise ValidationError(f"elements[{typ}]", f"expected an integer array (ne, {k}), got shape {conn.shape}")
            if conn.size and (conn.min() < 0 or conn.max() >= n):
                raise ValidationError(f"elements[{typ}]", f"node numbers out of range 0..{n - 1}")
            conn = conn.astype(np.int64)
            conn.setflags(write=False)
            elements[typ] = conn
        object.__setattr__(self, "elements", elements)
        trigs = np.asarray(self.surface_trigs)
        if trigs.ndim != 2 or trigs.shape[1] != 3 or not np.issubdtype(trigs.dtype, np.integer):
            raise ValidationError("surface_trigs", f"expected an integer array (nt, 3), got shape {trigs.shape}")
        if trigs.size and (trigs.min() < 0 or trigs.max() >= n):
            raise ValidationError("surface_trigs", f"node numbers out of range 0..{n - 1}")
        trigs = trigs.astype(np.int64)
        trigs.setflags(write=False)
        object.__setattr__(self, "surface_trigs", trigs)
        if not isinstance(self.node_sets, dict):
            raise ValidationError("node_sets", "expected a dict {name: NodeSet}")
        for key, ns in self.node_sets.items():
            if not isinstance(ns, NodeSet):
                raise ValidationError(f"node_sets[{key}]", f"expected a NodeSet, got {type(ns).__name__}")
            if ns.name != key:
                raise ValidationError(f"node_sets[{key}]", f"key differs from the set's name {ns.name!r}")
            if ns.nodes.max() >= n:
                raise ValidationError(f"node_sets[{key}].nodes", f"node numbers out of range 0..{n - 1}")
        if "clamp" not in self.node_sets:
            raise ValidationError("node_sets", "expected a 'clamp' node set (test-stand boundary)")
        if not isinstance(self.material, MaterialParams):
            raise ValidationError("material", "expected MaterialParams")
        if not isinstance(self.provenance, dict):
            raise ValidationError("provenance", "expected a dict of strings")
        object.__setattr__(self, "provenance", {str(k): str(v) for k, v in self.provenance.items()})

    # -- sizes and queries -------------------------------------------------------------------
    @property
    def n_nodes(self) -> int:
        return self.nodes.shape[0]

    @property
    def n_dofs(self) -> int:
        return 3 * self.nodes.shape[0]

    def node_set(self, name: str) -> NodeSet:
        """The node set ``name``; a ValidationError lists the known names otherwise."""
        try:
            return self.node_sets[name]
        except KeyError:
            raise ValidationError("node_sets", f"no node set {name!r}; known: {sorted(self.node_sets)}") from None

    def total_mass(self) -> float:
        """``e^T M e`` for a unit rigid translation ``e`` along x, kg."""
        e = np.zeros(self.n_dofs)
        e[0::3] = 1.0
        return float(e @ (self.M @ e))

    def volume(self) -> float:
        """Volume of the (straight-sided) element corners, m^3 (Tet4/Tet10 only)."""
        conn = self.elements.get("Tet10", self.elements.get("Tet4"))
        if conn is None:
            raise ValidationError("elements", "volume() needs Tet4 or Tet10 elements")
        P = self.nodes
        a, b, c, d = (P[conn[:, i]] for i in range(4))
        return float(np.sum(np.abs(np.einsum("ij,ij->i", b - a, np.cross(c - a, d - a)))) / 6.0)


# -- files ------------------------------------------------------------------------------------

def save_mesh(mesh: StructureMesh, path) -> Path:
    """Write ``mesh`` as a ``masv-femesh`` v1 ``.npz`` file atomically; returns the path."""
    path = Path(path)
    names = list(mesh.node_sets)
    offsets = np.cumsum([0] + [mesh.node_sets[k].nodes.size for k in names])
    arrays = dict(
        format_name=np.array(FORMAT_NAME), format_version=np.array(FORMAT_VERSION),
        units=np.array(json.dumps(UNITS)), provenance=np.array(json.dumps(mesh.provenance)),
        nodes=mesh.nodes,
        M_data=mesh.M.data, M_indices=mesh.M.indices, M_indptr=mesh.M.indptr,
        K_data=mesh.K.data, K_indices=mesh.K.indices, K_indptr=mesh.K.indptr,
        element_types=np.array(list(mesh.elements)),
        surface_trigs=mesh.surface_trigs,
        set_names=np.array(names), set_offsets=offsets,
        set_nodes=np.concatenate([mesh.node_sets[k].nodes for k in names]),
        set_weights=np.concatenate([mesh.node_sets[k].weights for k in names]),
        material=np.array([mesh.material.E, mesh.material.nu, mesh.material.rho]),
    )
    for typ, conn in mesh.elements.items():
        arrays[f"element:{typ}"] = conn
    with atomic_path(path, suffix=".npz") as tmp:
        np.savez_compressed(tmp, **arrays)
    return path


def load_mesh(path) -> StructureMesh:
    """Read and validate a ``masv-femesh`` file; errors name the file and the field."""
    path = Path(path)
    required = ["nodes", "M_data", "M_indices", "M_indptr", "K_data", "K_indices", "K_indptr",
                "element_types", "surface_trigs", "set_names", "set_offsets", "set_nodes",
                "set_weights", "material", "provenance"]
    d = read_npz(path, FORMAT_NAME, FORMAT_VERSION, required)
    try:
        nodes = d["nodes"]
        if nodes.ndim != 2 or nodes.shape[1] != 3:
            raise ValidationError("nodes", f"expected shape (n, 3), got {nodes.shape}")
        n = 3 * nodes.shape[0]
        mats = {}
        for key in ("M", "K"):
            try:
                mats[key] = sp.csr_matrix((d[f"{key}_data"], d[f"{key}_indices"], d[f"{key}_indptr"]), shape=(n, n))
            except (ValueError, IndexError) as exc:
                raise ValidationError(key, f"inconsistent CSR arrays ({exc})") from exc
        elements = {}
        for typ in d["element_types"]:
            typ = str(typ)
            if f"element:{typ}" not in d:
                raise ValidationError(f"element:{typ}", "missing from the file")
            elements[typ] = d[f"element:{typ}"]
        off = d["set_offsets"]
        names = [str(s) for s in d["set_names"]]
        if off.shape != (len(names) + 1,) or off[-1] != d["set_nodes"].size or d["set_weights"].shape != d["set_nodes"].shape:
            raise ValidationError("set_offsets", "inconsistent node-set arrays")
        sets = {nm: NodeSet(nm, d["set_nodes"][off[i]:off[i + 1]], d["set_weights"][off[i]:off[i + 1]])
                for i, nm in enumerate(names)}
        if len(sets) != len(names):
            raise ValidationError("set_names", "duplicate node-set names")
        E, nu, rho = (float(x) for x in d["material"])
        return StructureMesh(nodes=nodes, M=mats["M"], K=mats["K"], elements=elements,
                             surface_trigs=d["surface_trigs"], node_sets=sets,
                             material=MaterialParams(E=E, nu=nu, rho=rho),
                             provenance=json.loads(str(d["provenance"])))
    except ValidationError as exc:
        raise exc.in_file(path) from exc
    except (ValueError, TypeError, IndexError, KeyError) as exc:
        raise ValidationError(str(path), f"inconsistent mesh data ({type(exc).__name__}: {exc})", path=path) from exc


# -- Exudyn ------------------------------------------------------------------------------------

def to_exudyn_fem(mesh: StructureMesh):
    """An ``exudyn.FEM.FEMinterface`` holding exactly this mesh's data.

    Nodes, elements (``Tet10`` in Exudyn's node order), mass and stiffness matrices (same CSR,
    same DoF order), the flat surface triangles and every node set (with its weights) are set
    directly, so the multibody side uses the same numbers as the modal analysis.
    """
    from exudyn.FEM import FEMinterface

    fem = FEMinterface()
    fem.nodes = {"Position": np.array(mesh.nodes)}
    fem.elements = [dict({"Name": "masv-femesh"}, **{t: np.array(c) for t, c in mesh.elements.items()})]
    fem.massMatrix = mesh.M.copy()
    fem.stiffnessMatrix = mesh.K.copy()
    fem.surface = [{"Name": "meshSurface", "Trigs": np.array(mesh.surface_trigs)}]
    fem.nodeSets = [{"Name": ns.name, "NodeNumbers": np.array(ns.nodes), "NodeWeights": np.array(ns.weights),
                     "type": "boundary"} for ns in mesh.node_sets.values()]
    fem.metaData["source"] = "masv-femesh"
    return fem
