"""The modal route (what the paper did): Nastran's own SOL 103 modes, given beside the matrices,
into MASV's modal data.

The modes are those of the structure with the engines as rigid bodies on their gimbals (the
system of :mod:`fem_models.system`): mass-normalised eigenvectors on every grid's translations
(components 1-3) and on two scalar points per engine holding its gimbal angles (pitch, yaw; ids
``[[gimbal]] angle_points`` of the interface), with the eigenvalues omega^2 (rad/s)^2.  They come
from an OP2 file (OUGV1 and its eigenvalues, :func:`fem_models.io.nastran.read_modes`) or from an
OP4 file with ``PHG`` and ``LAMA`` (or ``LAMBDA``) and their DoF map ``model.modes_dofmap``
(:mod:`fem_models.io.dofmap`).

:func:`system_modes` converts them to SI (mass-normalised shapes: translations ``/ sqrt(f_m)``,
angles ``/ (sqrt(f_m) f_L)``, eigenvalues unchanged) and to the system's independent coordinates
``q`` (``u_s = S q``: the structure part by least squares, exact when the shapes obey the clamp and
the rigid patches; the angles directly), and checks them: every grid and angle present, the shapes
compatible with the system's constraints (relative residual below :data:`CONSTRAINT_TOL`) and
M-orthonormal in the system's mass matrix (:data:`ORTHO_TOL`).  :func:`imported_modal_data` then
makes them MASV's modal data through :func:`fem_models.modes.modal_data_from_modes` (exact residual
from the same matrices), exactly as the project's own modes.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np
import scipy.sparse.linalg as spla

from masv.validation import ValidationError

from .interface import Interface, load_interface
from .nastran import NastranModes

#: Shapes that do not satisfy the system's constraints (clamp rows zero, rigid patches) to this
#: relative residual are not modes of this system: a wrong map or another model.  Single-precision
#: OUGV1 output (7 digits) gives about 1e-7.
CONSTRAINT_TOL = 1e-5
#: ``|V^T M V - I|`` above this: the file's modes are not mass-normalised (EIGRL NORM = MASS) in
#: this mass matrix, or belong to another one.
ORTHO_TOL = 1e-5


def read_op4_modes(path, dmap_path, dset: str = "g") -> NastranModes:
    """``PHG`` + ``LAMA``/``LAMBDA`` of an OP4 file with the DoF map of the PHG rows."""
    import scipy.sparse as sp

    from . import op4
    from .dofmap import read_dof_map

    path = Path(path)
    if not path.is_file():
        raise ValidationError("model.modes", f"file not found: {path}")
    try:
        mats = op4.read(path)
    except Exception as exc:
        raise ValidationError("model.modes", f"{path.name}: not a readable OP4 file ({exc})") from exc
    if "phg" not in mats:
        raise ValidationError("model.modes", f"{path.name}: no PHG (eigenvector) matrix; it holds {sorted(mats)}")
    lam_key = next((k for k in ("lama", "lambda") if k in mats), None)
    if lam_key is None:
        raise ValidationError("model.modes", f"{path.name}: no LAMA / LAMBDA (eigenvalue) matrix; it holds {sorted(mats)}")
    phi = sp.csr_matrix(mats["phg"]).toarray() if sp.issparse(mats["phg"]) or mats["phg"].dtype == object else np.asarray(mats["phg"], float)
    lam = mats[lam_key]
    lam = (sp.csr_matrix(lam).toarray() if sp.issparse(lam) or np.asarray(lam).dtype == object else np.asarray(lam, float)).ravel()
    if lam.size != phi.shape[1]:
        raise ValidationError("model.modes", f"{path.name}: {lam.size} eigenvalues for {phi.shape[1]} eigenvectors")
    dmap = read_dof_map(dmap_path, dset, where="model.modes_dofmap")
    if dmap.size != phi.shape[0]:
        raise ValidationError("model.modes_dofmap", f"the DoF map ({dmap.source}) has {dmap.size} rows, PHG has "
                                                    f"{phi.shape[0]}: they do not belong together")
    return NastranModes(lam, phi, np.column_stack([dmap.grid, dmap.comp]))


def read_interface_modes(interface: Interface) -> NastranModes:
    """The modes ``model.modes`` of a Nastran interface (OP2, or OP4 with ``model.modes_dofmap``)."""
    if "modes" not in interface.model:
        raise ValidationError("model.modes", "the interface gives no modes")
    path = interface.model["modes"]
    if path.suffix.lower() == ".op4":
        return read_op4_modes(path, interface.model["modes_dofmap"], interface.names.get("modes_dofmap_set", "g"))
    from .nastran import read_modes
    return read_modes(path)


def system_modes(system, ids: np.ndarray, modes: NastranModes, interface: Interface) -> tuple:
    """``(w2 (k,), V (nq, k))``: the file's modes in SI on the system's coordinates, sorted (module docstring)."""
    u = interface.units
    grid, comp = modes.dof[:, 0].astype(np.int64), modes.dof[:, 1].astype(np.int64)
    pos = {int(g): k for k, g in enumerate(ids)}
    n = ids.size
    k = modes.lam.size
    # structure translations
    tr = (comp >= 1) & (comp <= 3) & np.isin(grid, ids)
    us = np.full((3 * n, k), np.nan)
    us[[3 * pos[int(g)] + int(c) - 1 for g, c in zip(grid[tr], comp[tr])]] = modes.phi[tr]
    if np.isnan(us).any():
        miss = sorted({int(ids[r // 3]) for r in np.flatnonzero(np.isnan(us[:, 0]))})
        raise ValidationError("model.modes", f"{len(miss)} grids of the model have no translation rows in the modes: {miss[:10]}")
    us /= np.sqrt(u.f_m)
    rot = (comp >= 4) & (comp <= 6)
    if np.any(modes.phi[rot] != 0):
        g = int(grid[rot][np.flatnonzero(np.any(modes.phi[rot] != 0, axis=1))[0]])
        raise ValidationError("model.modes", f"the eigenvectors rotate grid {g}: only 3-DoF solid grids are supported")
    V = np.zeros((system.n_dofs, k))
    for i, e in enumerate(system.engines):
        if e.name not in interface.angle_points:
            raise ValidationError(f"gimbal[{i}].angle_points", f"no scalar points for engine {e.name!r}'s gimbal angles")
        for j, sp_id in enumerate(interface.angle_points[e.name]):
            hit = np.flatnonzero((grid == sp_id) & (comp <= 1) & ~np.isin(grid, ids))
            if hit.size != 1:
                raise ValidationError(f"gimbal[{i}].angle_points", f"scalar point {sp_id} ({('pitch', 'yaw')[j]} of "
                                                                   f"{e.name}) is not a row of the modes")
            V[e.beta_index[j]] = modes.phi[hit[0]] / (np.sqrt(u.f_m) * u.f_L)
    # structure part: u_s = S q by least squares on the columns that move the structure
    S = system.S.tocsc()
    cols = np.setdiff1d(np.arange(system.n_dofs), system.beta_index)
    Sc = S[:, cols]
    lu = spla.splu((Sc.T @ Sc).tocsc())
    V[cols] = lu.solve(np.ascontiguousarray(Sc.T @ us))
    res = np.linalg.norm(S @ V - us, axis=0) / np.maximum(np.linalg.norm(us, axis=0), 1e-300)
    # gimbal-only modes move no structure point: their residual is 0/0, measured by the angles
    worst = float(np.max(np.where(np.linalg.norm(us, axis=0) > 0, res, 0.0)))
    if worst > CONSTRAINT_TOL:
        raise ValidationError("model.modes", f"the mode shapes do not satisfy the system's clamp and rigid patches "
                                             f"(relative residual {worst:.2e} > {CONSTRAINT_TOL:g}): not modes of this "
                                             "model with these patches, or a wrong DoF map")
    G = V.T @ (system.M @ V)
    ortho = float(np.abs(G - np.eye(k)).max())
    if ortho > ORTHO_TOL:
        raise ValidationError("model.modes", f"the modes are not M-orthonormal in the model's mass matrix "
                                             f"(max |Phi^T M Phi - I| = {ortho:.2e} > {ORTHO_TOL:g}): normalise them to "
                                             "unit modal mass (EIGRL NORM=MASS), or they belong to another mass matrix")
    order = np.argsort(modes.lam)
    return np.asarray(modes.lam, float)[order], V[:, order], {"constraint_residual": worst, "orthonormality": ortho}


def imported_modal_data(system, interface, *, zeta: float = 0.0, residual: bool = True):
    """MASV's modal data from the interface's modes (module docstring); ``(modal, w2, V, info)``."""
    from ..modes import modal_data_from_modes
    from .nastran import read_bulk

    if not isinstance(interface, Interface):
        interface = load_interface(interface)
    if interface.format != "nastran":
        raise ValidationError("model.modes", "the modal route reads Nastran modes (OP2 or OP4)")
    ids = read_bulk(interface.model["bulk"]).ids
    modes = read_interface_modes(interface)
    w2, V, info = system_modes(system, ids, modes, interface)
    md = modal_data_from_modes(system, w2, V, zeta=zeta, residual=residual,
                               provenance={"solver": f"imported: {Path(interface.model['modes']).name} (modal route)"})
    return md, w2, V, info
