"""V3 and V4: the FE side on its own.

V3: the structure's mass from the FE mass matrix against rho x (isoparametric element volume), and
the yardstick beam: a clamped steel box 2.0 x 0.1 x 0.14 m meshed like the structures, first
bending in both planes against Euler-Bernoulli, converging under refinement.
V4: the exact residual flexibility (SPEC 6.4, one factorisation) plus the computed modes against the
dense sum over ALL elastic modes of a coarse model of the same hardware.
"""
from __future__ import annotations

import math

import numpy as np
import scipy.linalg as sla
import scipy.optimize as sopt
import scipy.sparse.linalg as spla

from .. import tolerances as tol
from ..checks import CaseResult, bound_check, flag_check, relative_check
from ..compare import tet10_volume

#: The yardstick cantilever (m, Pa, kg/m^3): L/h >= 14, so the Timoshenko correction is < 0.3 %.
BEAM = {"L": 2.0, "b": 0.1, "h": 0.14, "E": 2.0e11, "nu": 0.3, "rho": 7850.0}
#: Mesh sizes of the beam (m): the check at the first, convergence from the first to the second.
BEAM_MAXH = (0.1, 0.05)
#: V4 solves the generalised eigenproblem of the whole FE system densely: models above this many
#: DoF (about 0.2 GB per dense matrix, a minute of LAPACK) are coarsened first.
V4_MAX_DENSE_DOFS = 3500
#: Coarsening factors of the case's mesh size tried for V4, in order.
V4_COARSENING = (1.5, 2.0, 3.0, 4.0)
#: A coarsening is meshed only if its estimated FE DoF (``fem_models.structures.estimate_mesh``,
#: good to a factor 1.5; the coupled system has fewer DoF than the mesh, its rigid patches
#: condensed) are below this multiple of :data:`V4_MAX_DENSE_DOFS`: the others would be meshed and
#: assembled only to be refused (on the core stage all four: 15,000 DoF each, 15 s).
V4_ESTIMATE_SLACK = 2.0
#: The fallback when even the coarsest mesh of the case is too large: the embedded single engine.
V4_FALLBACK = ("single-engine", 0.3)
#: Elastic modes computed (beyond the gimbal modes) in the V4 model: the residual covers the rest.
V4_ELASTIC_MODES = 10


def cantilever_root() -> float:
    """First root of ``cos(x) cosh(x) = -1`` (clamped-free Euler-Bernoulli beam), 1.8751040687..."""
    return float(sopt.brentq(lambda x: math.cos(x) * math.cosh(x) + 1.0, 1.5, 2.2, xtol=1e-15))


def v3(mesh, res: CaseResult, beam: CaseResult | None = None):
    """V3 on ``mesh``: its mass, then the yardstick beam (:func:`v3_beam`), or the beam checks of
    ``beam`` (the result of :func:`fe_checks` from a worker process)."""
    rho = mesh.material.rho
    V, kinds = 0.0, []
    if not any(t in ("Tet4", "Tet10") for t in mesh.elements):    # a beam/shell model (Nastran matrix route)
        _v3_bulk_mass(mesh, res)
        if beam is None:
            v3_beam(res)
        else:
            res.checks += [c for c in beam.checks if c.id == "V3"]
        return
    for typ, conn in sorted(mesh.elements.items()):    # an imported model may have Tet4 (CTETRA/C3D4)
        if typ == "Tet10":
            V += tet10_volume(mesh.nodes, conn)
        else:
            X = mesh.nodes[conn[:, :4]]
            V += float(np.abs(np.einsum("ij,ij->i", X[:, 1] - X[:, 0],
                                        np.cross(X[:, 2] - X[:, 0], X[:, 3] - X[:, 0]))).sum() / 6.0)
        kinds.append(typ)
    res.checks.append(relative_check("V3", "structure mass", "kg", rho * V, f"rho x isoparametric {'+'.join(kinds)} volume",
                                     mesh.total_mass(), "FE mass matrix e^T M e", tol.V3_MASS_REL))
    if beam is None:
        v3_beam(res)
    else:
        res.checks += [c for c in beam.checks if c.id == "V3"]


def _v3_bulk_mass(mesh, res: CaseResult) -> None:
    """V3 mass of a beam/shell model: e^T M e against the mass its bulk data states (rho t A, rho A L,
    CONM2; :func:`fem_models.io.gset.bulk_mass`), or not applicable when the importer could not
    compute it (said as a finding)."""
    from ..checks import Finding
    ref = mesh.provenance.get("bulk_mass_kg")
    if ref is None:
        res.findings.append(Finding("V3 structure mass not applicable: the model's bulk data has mass cards the "
                                    "importer does not integrate", "info", "V3"))
        return
    res.checks.append(relative_check("V3", "structure mass", "kg", float(ref), "bulk data: rho t A + rho A L + CONM2",
                                     mesh.total_mass(), "FE mass matrix e^T M e", tol.V3_MASS_REL))


def v3_beam(res: CaseResult) -> None:
    """V3's yardstick beam: first bending against Euler-Bernoulli, convergence under refinement
    (needs nothing of the case)."""
    from fem_models.modes import arpack_start
    from fem_models.structures import cantilever_box

    L, b, h, E, nu, rho_b = (BEAM[k] for k in ("L", "b", "h", "E", "nu", "rho"))
    lam = cantilever_root()
    errs = []
    for maxh in BEAM_MAXH:
        beam = cantilever_box(L, b, h, E, nu, rho_b, maxh)
        keep = np.ones(beam.n_dofs, bool)
        keep[(3 * beam.node_set("clamp").nodes[:, None] + np.arange(3)).ravel()] = False
        Kc, Mc = beam.K[keep][:, keep].tocsc(), beam.M[keep][:, keep].tocsc()
        w2 = spla.eigsh(Kc, k=2, M=Mc, sigma=-1.0, which="LM", return_eigenvectors=False,
                        v0=arpack_start(Kc.shape[0]))    # seeded: the same digits on every run
        f = np.sort(np.sqrt(w2)) / (2 * math.pi)
        fe = [lam**2 * math.sqrt(E * I / (rho_b * b * h * L**4)) / (2 * math.pi) for I in (h * b**3 / 12, b * h**3 / 12)]
        if maxh == BEAM_MAXH[0]:
            for k, plane in enumerate(("weak", "strong")):
                res.checks.append(relative_check("V3", f"cantilever first bending ({plane} axis), maxh {maxh} m", "Hz",
                                                 fe[k], "Euler-Bernoulli", f[k], "FEM Tet10", tol.V3_BEAM_REL,
                                                 note="Timoshenko correction < 0.3 % at L/h >= 14"))
        errs.append(abs(f[0] / fe[0] - 1))
    res.checks.append(flag_check("V3", f"cantilever converges under refinement ({errs[0]:.2%} at {BEAM_MAXH[0]} m -> "
                                 f"{errs[1]:.2%} at {BEAM_MAXH[1]} m)", errs[1] < errs[0], "Euler-Bernoulli", "FEM Tet10"))


def v3_rigid_body(f, res: CaseResult) -> None:
    """A free (flight) structure: the vehicle's rigid-body mass ``(R^T M R)_tt`` (R the rigid
    translation with the gimbals locked, :func:`fem_models.system.rigid_body_motion`) against the
    closed form rho x (isoparametric Tet10 volume) + the engines' masses + the payload's."""
    from fem_models.modes import vehicle_mass_matrix

    hw, mesh = f.hardware, f.mesh
    m_ref = mesh.material.rho * tet10_volume(mesh.nodes, mesh.elements["Tet10"]) + sum(e.mass.mass for e in hw.engines)
    m_ref += hw.payload.mass if hw.payload is not None else 0.0
    Mr = vehicle_mass_matrix(f.system)
    res.checks.append(relative_check("V3", "free vehicle rigid-body mass (structure + engines + payload)", "kg", m_ref,
                                     "rho x Tet10 volume + engine and payload masses", float(np.mean(np.diag(Mr)[:3])),
                                     "FE mass matrix R^T M R (rigid translation, gimbals locked)", tol.V3_MASS_REL,
                                     note="the three translations; the coupling terms give the centre of mass"))


def _v4_model(hw, system=None):
    """The FE system V4 solves densely: the case's structure at the finest coarsening that fits
    :data:`V4_MAX_DENSE_DOFS`, else the fallback structure.

    Returns ``(hardware, system, why, fallback)``: ``why`` says which model was solved and why,
    ``fallback`` is true when it is not the case's own structure (a finding, never silent).  An
    imported structure (``system``: its FE system) has no generator to coarsen it with: it is
    solved as it is (:func:`v4` reports V4 as not applicable when it is too large)."""
    from fem_models.structures import build_structure, estimate_mesh
    from fem_models.system import assemble_system

    if hw.structure.imported:
        return hw, system, f"the imported model itself ({system.M.shape[0]} DoF)", False
    maxh = hw.structure.maxh
    sizes = []
    for factor in V4_COARSENING:
        est = estimate_mesh(hw, maxh * factor).n_dofs
        if est > V4_ESTIMATE_SLACK * V4_MAX_DENSE_DOFS:
            sizes.append(f"about {est} (estimated)")
            continue                          # far too large: not worth meshing
        system = assemble_system(build_structure(hw, maxh=maxh * factor), hw)
        if system.M.shape[0] <= V4_MAX_DENSE_DOFS:
            return hw, system, f"the case's structure at maxh {maxh * factor:.3g} m ({factor:g} x the case's)", False
        sizes.append(str(system.M.shape[0]))
    from fem_models.configs import load_config
    name, fb_maxh = V4_FALLBACK
    small = load_config(name)
    if hw.boundary != small.boundary:       # keep the case's boundary (free: the inertia-relief form)
        import dataclasses
        small = dataclasses.replace(small, gravity=np.zeros(3), structure=dataclasses.replace(
            small.structure, boundary=hw.boundary, payload=hw.payload))
        name = f"{name} ({hw.boundary}, with the case's payload)" if hw.payload is not None else f"{name} ({hw.boundary})"
    why = (f"the case's structure has {sizes[-1]} DoF even at {V4_COARSENING[-1]:g} x its mesh size, above "
           f"the {V4_MAX_DENSE_DOFS} DoF of a dense all-mode solve: V4 runs on the embedded {name!r} structure "
           f"(maxh {fb_maxh} m) instead, which tests the same residual code, not this case's structure")
    return small, assemble_system(build_structure(small, maxh=fb_maxh), small), why, True


def v4(hw, res: CaseResult, system=None):
    """Exact residual + computed modes against the dense sum over all modes, on a coarse model.

    ``system``: the case's FE system, needed when the structure is imported (then V4 runs on it if
    it has at most :data:`V4_MAX_DENSE_DOFS` DoF, else V4 is reported not applicable, with why)."""
    from fem_models.modes import compute_modal_data

    if hw.structure.imported and system.M.shape[0] > V4_MAX_DENSE_DOFS:
        res.add_finding(f"V4 not applicable: the imported model has {system.M.shape[0]} DoF, above the "
                        f"{V4_MAX_DENSE_DOFS} DoF of a dense all-mode solve, and an imported model has no generator "
                        "to coarsen it with; the residual code is tested by V4 on the embedded cases", "warning", "V4")
        return
    hw, system, why, fallback = _v4_model(hw, system)
    if fallback:
        res.add_finding(f"V4: {why}", "warning", "V4")
    md = compute_modal_data(system, hw, n_modes=system.n_rigid + V4_ELASTIC_MODES, residual=True)
    w2, V = sla.eigh(system.K.toarray(), system.M.toarray())
    nr = md.n_rigid
    g = V[:, nr:].T @ system.B
    C_all = g.T @ (g / w2[nr:, None])
    C = md.R_res + md.gamma[nr:].T @ (md.gamma[nr:] / md.omega[nr:, None] ** 2)
    err = float(np.abs(C - C_all).max() / np.abs(C_all).max())
    res.checks.append(bound_check("V4", f"stroke compliance R_res + {md.n_eigenmodes - nr} modes + {md.n_residual_vectors} residual vectors vs all {w2.size - nr} modes "
                                  f"({hw.name}, {system.M.shape[0]} DoF)", "1", err, "relative", tol.V4_REL,
                                  "dense sum over all elastic modes", "one-factorisation residual (SPEC 6.4)",
                                  note=f"max entry error / max entry; model: {why}"))
    # the gimbal ports (SPEC 4.6): their compliance is carried by the modes and the residual vectors
    rows = np.vstack([np.vstack([e.psi_tilde.toarray(), e.psi_beta.toarray(), e.phi_0.toarray()]) for e in system.engines])
    g_all = V[:, nr:].T @ rows.T
    C_all = g_all.T @ (g_all / w2[nr:, None])
    p_md = np.vstack([np.vstack([e.psi_tilde, e.psi_beta, e.phi_0]) for e in md.engines])[:, nr:]
    C_md = p_md @ (p_md.T / md.omega[nr:, None] ** 2)
    err = float(np.abs(C_md - C_all).max() / np.abs(C_all).max())
    res.checks.append(bound_check("V4", f"gimbal-port compliance: {md.n_eigenmodes - nr} modes + {md.n_residual_vectors} "
                                  f"residual vectors vs all {w2.size - nr} modes ({hw.name})", "1", err, "relative",
                                  tol.V4_PORT_REL, "dense sum over all elastic modes", "modes + gimbal residual vectors (SPEC 4.6)",
                                  note="relative rotation, engine rotation and translation at every gimbal, every load "
                                       "pair; max entry error / max entry"))


def fe_checks(hw) -> CaseResult:
    """V3's beam and V4 on ``hw`` (an embedded structure: V4 meshes its own coarse model), into a
    scratch result: what a worker process computes from the start of a run (both need nothing the
    run builds), for :func:`v3` (``beam``) and :func:`v4_from` to take."""
    res = CaseResult("fe-checks", "")
    v3_beam(res)
    v4(hw, res)
    return res


def v4_from(done: CaseResult, res: CaseResult) -> None:
    """V4's checks and findings of :func:`fe_checks`' result ``done``, in their order."""
    res.checks += [c for c in done.checks if c.id == "V4"]
    res.findings += list(done.findings)
