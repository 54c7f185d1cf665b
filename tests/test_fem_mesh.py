"""V3 and the mesh contract: cantilever frequencies vs beam theory, mass, DoF/node order, files,
Exudyn hand-over, bad input."""
import dataclasses
import math

import numpy as np
import pytest
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from masv.validation import ValidationError
from fem_models.configs import load_config
from fem_models.hardware import MaterialParams
from fem_models.mesh import NodeSet, load_mesh, save_mesh, to_exudyn_fem
from fem_models.structures import build_structure, cantilever_box, check_node_sets

E, NU, RHO = 2.0e11, 0.3, 7850.0
L, B, H = 2.0, 0.1, 0.14


def clamped_modes(mesh, k):
    keep = np.ones(mesh.n_dofs, bool)
    keep[(3 * mesh.node_set("clamp").nodes[:, None] + np.arange(3)).ravel()] = False
    Kf = mesh.K[keep][:, keep].tocsc()
    Mf = mesh.M[keep][:, keep].tocsc()
    w2 = spla.eigsh(Kf, k=k, M=Mf, sigma=-1.0, which="LM", return_eigenvectors=False)
    return np.sort(np.sqrt(w2)) / 2 / math.pi


def euler_bernoulli_hz(I, A):
    return 1.875104068711961**2 * math.sqrt(E * I / (RHO * A * L**4)) / 2 / math.pi


@pytest.fixture(scope="module")
def beams():
    return {h: cantilever_box(L, B, H, E, NU, RHO, h) for h in (0.1, 0.05)}


def test_cantilever_first_bending_vs_beam_theory(beams):
    A = B * H
    f_weak = euler_bernoulli_hz(H * B**3 / 12, A)
    f_strong = euler_bernoulli_hz(B * H**3 / 12, A)
    # Timoshenko (shear + rotary inertia) lowers these by < 0.3 % at L/h >= 14: within the band
    f = clamped_modes(beams[0.05], 2)
    assert f[0] == pytest.approx(f_weak, rel=0.02)
    assert f[1] == pytest.approx(f_strong, rel=0.02)


def test_cantilever_converges_under_refinement(beams):
    A = B * H
    f_weak = euler_bernoulli_hz(H * B**3 / 12, A)
    err = [abs(clamped_modes(beams[h], 1)[0] - f_weak) / f_weak for h in (0.1, 0.05)]
    assert err[1] < err[0]
    assert beams[0.05].n_dofs > beams[0.1].n_dofs


def test_total_mass_is_rho_volume(beams):
    for mesh in beams.values():
        assert mesh.total_mass() == pytest.approx(RHO * L * B * H, rel=1e-10)
        assert mesh.volume() == pytest.approx(L * B * H, rel=1e-10)


def test_dof_order_rigid_motions(beams):
    mesh = beams[0.1]
    P = mesh.nodes
    for c in range(3):
        e = np.zeros(mesh.n_dofs)
        e[c::3] = 1.0
        assert np.abs(mesh.K @ e).max() < 1e-6 * abs(mesh.K).max()
        assert e @ (mesh.M @ e) == pytest.approx(RHO * L * B * H, rel=1e-10)
    # infinitesimal rotation about z: u = (-y, x, 0) at every node, only if DoF 3i+c is node i comp c
    u = np.zeros((mesh.n_nodes, 3))
    u[:, 0], u[:, 1] = -P[:, 1], P[:, 0]
    assert np.abs(mesh.K @ u.ravel()).max() < 1e-6 * abs(mesh.K).max()


def test_tet10_node_order_is_exudyn(beams):
    conn = beams[0.1].elements["Tet10"]
    P = beams[0.1].nodes
    for k, (i, j) in enumerate([(0, 1), (1, 2), (2, 0), (0, 3), (1, 3), (2, 3)]):
        np.testing.assert_allclose(P[conn[:, 4 + k]], 0.5 * (P[conn[:, i]] + P[conn[:, j]]), atol=1e-12)


def test_symmetry_and_diagonal(beams):
    for m in beams.values():
        for A in (m.M, m.K):
            assert abs(A - A.T).max() <= 1e-12 * abs(A).max()
            assert np.all(A.diagonal() > 0)


@pytest.fixture(scope="module")
def single():
    hw = load_config("single-engine")
    return hw, build_structure(hw)


def test_patch_centroids_are_hardware_points(single):
    hw, mesh = single
    for e in hw.engines:
        np.testing.assert_allclose(mesh.node_set(f"gimbal:{e.name}").centroid(mesh.nodes), e.gimbal, atol=1e-9)
    for a in hw.actuators:
        np.testing.assert_allclose(mesh.node_set(f"attach:{a.name}").centroid(mesh.nodes), a.structure_point, atol=1e-9)


def test_file_round_trip_and_exudyn(single, tmp_path):
    hw, mesh = single
    path = save_mesh(mesh, tmp_path / "m.npz")
    m2 = load_mesh(path)
    assert abs(m2.K - mesh.K).max() == 0 and abs(m2.M - mesh.M).max() == 0
    np.testing.assert_array_equal(m2.nodes, mesh.nodes)
    assert set(m2.node_sets) == set(mesh.node_sets)
    fem = to_exudyn_fem(m2)
    assert fem.NumberOfNodes() == mesh.n_nodes
    assert abs(fem.GetStiffnessMatrix() - mesh.K).max() == 0
    # Exudyn's own area weights from the same surface agree with ours
    ns = mesh.node_set(f"attach:{hw.actuators[0].name}")
    w = fem.GetNodeWeightsFromSurfaceAreas(ns.nodes)
    np.testing.assert_allclose(w, ns.weights, rtol=1e-10)


def test_corrupt_file_is_rejected(single, tmp_path):
    _, mesh = single
    path = save_mesh(mesh, tmp_path / "m.npz")
    d = dict(np.load(path))
    d["K_data"] = d["K_data"].copy()
    d["K_data"][1] *= 2.0  # breaks symmetry
    np.savez(tmp_path / "bad.npz", **d)
    with pytest.raises(ValidationError, match="K"):
        load_mesh(tmp_path / "bad.npz")
    d = dict(np.load(path))
    d["set_weights"] = d["set_weights"] * 1.5
    np.savez(tmp_path / "bad2.npz", **d)
    with pytest.raises(ValidationError, match="weights"):
        load_mesh(tmp_path / "bad2.npz")
    d = dict(np.load(path))
    d["nodes"] = d["nodes"].copy()
    d["nodes"][0, 0] = np.nan
    np.savez(tmp_path / "bad3.npz", **d)
    with pytest.raises(ValidationError, match="nodes"):
        load_mesh(tmp_path / "bad3.npz")


def test_bad_node_sets(single):
    _, mesh = single
    P = mesh.nodes
    sets = dict(mesh.node_sets)
    with pytest.raises(ValidationError, match="missing patch"):
        check_node_sets(sets, P, {"attach:nonexistent": np.zeros(3)})
    g = sets["gimbal:E1"]
    over = dict(sets, **{"attach:E1-pitch": NodeSet("attach:E1-pitch", g.nodes[:5], np.full(5, 0.2))})
    with pytest.raises(ValidationError, match="overlapping"):
        check_node_sets(over, P, {})
    # three nodes on one edge line of the bottom face: collinear
    line = np.flatnonzero((np.abs(P[:, 1] + 0.15) < 1e-12) & (np.abs(P[:, 2]) < 1e-12))[:3]
    col = {"clamp": sets["clamp"], "gimbal:E1": NodeSet("gimbal:E1", line, np.full(3, 1 / 3))}
    with pytest.raises(ValidationError, match="collinear"):
        check_node_sets(col, P, {})
    with pytest.raises(ValidationError, match="off the structure"):
        check_node_sets(sets, P, {"gimbal:E1": np.array([0.0, 0.0, 1e-6])})
    with pytest.raises(ValidationError, match="weights"):
        NodeSet("x", np.array([1, 2]), np.array([0.5, 0.4]))
    with pytest.raises(ValidationError, match="duplicate"):
        NodeSet("x", np.array([1, 1]), np.array([0.5, 0.5]))


def test_bad_matrices_and_material(single):
    _, mesh = single
    with pytest.raises(ValidationError, match="material.E"):
        MaterialParams(E=0.0)
    with pytest.raises(ValidationError, match="material.rho"):
        cantilever_box(1.0, 0.1, 0.1, E, NU, -1.0, 0.1)
    with pytest.raises(ValidationError, match="material.nu"):
        MaterialParams(nu=0.5)
    K = mesh.K.tolil()
    K[0, 1] += 1.0e3 * abs(mesh.K).max()
    with pytest.raises(ValidationError, match="^K"):
        dataclasses.replace(mesh, K=K.tocsr())
    with pytest.raises(ValidationError, match="^M"):
        dataclasses.replace(mesh, M=sp.csr_matrix(mesh.M.shape))
    with pytest.raises(ValidationError, match="clamp"):
        dataclasses.replace(mesh, node_sets={k: v for k, v in mesh.node_sets.items() if k != "clamp"})


def test_actuator_point_off_the_generator(single):
    hw, _ = single
    a = hw.actuators[0]
    bad = dataclasses.replace(a, structure_point=a.structure_point + [0.0, 0.3, 0.0])
    hw2 = dataclasses.replace(hw, actuators=(bad,) + hw.actuators[1:])
    with pytest.raises(ValidationError, match="off the structure"):
        build_structure(hw2)


def test_corrupt_and_incomplete_mesh_files_name_the_file(tmp_path):
    import io
    import zipfile
    from fem_models.mesh import load_mesh, save_mesh
    from fem_models.structures import cantilever_box
    p = save_mesh(cantilever_box(1.0, 0.1, 0.1, 2e11, 0.3, 7850.0, maxh=0.1), tmp_path / "beam.npz")
    good = p.read_bytes()
    with zipfile.ZipFile(io.BytesIO(good)) as z:
        members = {n: z.read(n) for n in z.namelist()}

    def without(drop):
        buf = io.BytesIO()
        with zipfile.ZipFile(buf, "w") as z:
            for n, data in members.items():
                if n != drop:
                    z.writestr(n, data)
        return buf.getvalue()

    for name, data, words in [("trunc.npz", good[:1000], "npz"), ("junk.npz", b"\x00" * 64, "npz"),
                              ("nodes.npz", without("nodes.npy"), "nodes"),
                              ("version.npz", without("format_version.npy"), "format_version")]:
        q = tmp_path / name
        q.write_bytes(data)
        with pytest.raises(ValidationError) as exc:
            load_mesh(q)
        assert str(q) in str(exc.value) and words in str(exc.value), str(exc.value)


@pytest.mark.parametrize("maxh", [0.15, 0.3])
def test_mesh_estimate_is_within_a_factor_1_5_of_real_meshes(maxh):
    """estimate_mesh (no meshing) against netgen on single-engine meshes NOT used in its calibration."""
    from fem_models.structures import estimate_mesh
    hw = load_config("single-engine")
    est = estimate_mesh(hw, maxh)
    mesh = build_structure(hw, maxh=maxh)
    n = mesh.nodes.shape[0]
    assert 1 / 1.5 <= est.n_nodes / n <= 1.5
    assert est.n_dofs == 3 * est.n_nodes
    # bytes cover at least K and M in CSR
    assert est.bytes >= 2 * 12 * mesh.K.nnz / 1.5


def test_mesh_estimate_scales_as_maxh_cubed_when_fine():
    from fem_models.structures import estimate_mesh
    hw = load_config("single-engine")
    a, b = estimate_mesh(hw, 0.004), estimate_mesh(hw, 0.002)
    assert b.n_nodes / a.n_nodes == pytest.approx(8.0, rel=0.05)
    assert estimate_mesh(hw).n_nodes == estimate_mesh(hw, hw.structure.maxh).n_nodes
    with pytest.raises(ValidationError, match="maxh"):
        estimate_mesh(hw, float("inf"))
