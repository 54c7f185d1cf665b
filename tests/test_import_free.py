"""Free-free (flight) imported models and the inertia behind the semi-definite check.

* :func:`fem_models.io.inertia.inertia` against dense eigenvalues (Sylvester's law of inertia),
  including a matrix that needs 2x2 pivots.
* Round trip: the free single engine exported to Nastran (in-lbf-s) and Abaqus (SI) with
  ``boundary = "free"``, imported free, gives the native modes (6 rigid-body + 2 gimbal modes at
  0 Hz, the elastic ones to 1e-9) and the same inertia-relief residual; the core-stage flight case
  verifies with the same verdicts as natively (slow).
* Bad input: a free model whose K has a mechanism (a 7th zero mode), a clamped model with one, an
  indefinite free K, a free interface that names a clamp, a case whose boundary is not the
  imported model's.
"""
import numpy as np
import pytest
import scipy.sparse as sp

from fem_models.io.assemble import import_model, imported_structure
from fem_models.io.inertia import MECHANISM_HZ, determinate_support, inertia
from fem_models.io.units import unit_system
from fem_models.io.writers import gset_matrix, write_abaqus, write_nastran
from fem_models.mesh import save_mesh
from fem_models.modes import compute_modal_data
from fem_models.structures import build_structure
from masv.validation import ValidationError
from verification.cases import load_case

from .test_flight_boundary import free_single_engine
from .test_import_errors import _write_op4

N_ELASTIC = 10


def test_inertia_matches_dense_eigenvalues():
    rng = np.random.default_rng(3)
    for n_neg in (0, 1, 7):
        d = np.concatenate([-rng.uniform(0.5, 2.0, n_neg), rng.uniform(0.5, 2.0, 40 - n_neg)])
        Q, _ = np.linalg.qr(rng.standard_normal((40, 40)))
        A = Q @ np.diag(d) @ Q.T
        A = 0.5 * (A + A.T)
        assert inertia(sp.csr_matrix(A)) == (40 - n_neg, n_neg, 0)
    # a zero diagonal: Bunch-Kaufman needs a 2x2 pivot; eigenvalues +1, -1
    assert inertia(sp.csr_matrix(np.array([[0.0, 1.0], [1.0, 0.0]])))[:2] == (1, 1)


@pytest.fixture(scope="module")
def free_native():
    hw = free_single_engine()
    mesh = build_structure(hw, maxh=0.2)
    md = compute_modal_data(mesh, hw, n_modes=2 * len(hw.engines) + 6 + N_ELASTIC, zeta=0.0, residual=True)
    return hw, mesh, md


def test_determinate_support_makes_the_free_stiffness_definite(free_native):
    """Holding the 6 support DoF leaves K positive definite (no eigenvalue below MECHANISM_HZ),
    and holding only 5 of them leaves one rigid motion: exactly one zero mode."""
    _, mesh, _ = free_native
    held = determinate_support(mesh.nodes)
    assert held.size == 6
    keep = np.setdiff1d(np.arange(mesh.n_dofs), held)
    s = (2 * np.pi * MECHANISM_HZ) ** 2
    Kc, Mc = mesh.K[keep][:, keep], mesh.M[keep][:, keep]
    assert inertia(Kc - s * Mc)[1] == 0
    keep5 = np.setdiff1d(np.arange(mesh.n_dofs), held[:5])
    K5, M5 = mesh.K[keep5][:, keep5], mesh.M[keep5][:, keep5]
    assert inertia(K5 - s * M5)[1] == 1 and inertia(K5 + s * M5)[1] == 0


@pytest.mark.parametrize("fmt, units", [("nastran", "in-lbf-s"), ("abaqus", "SI")])
def test_free_round_trip(free_native, fmt, units, tmp_path):
    hw, mesh, modal = free_native
    (write_nastran if fmt == "nastran" else write_abaqus)(mesh, tmp_path, units=units, boundary="free")
    text = (tmp_path / "interface.toml").read_text()
    assert 'boundary = "free"' in text and "[vehicle_interface]" in text and "[clamp]" not in text
    back = import_model(tmp_path / "interface.toml", hardware=hw)
    assert back.provenance["boundary"] == "free"
    assert abs(back.K - mesh.K).max() / abs(mesh.K).max() < 1e-12
    assert np.array_equal(back.node_sets["clamp"].nodes, mesh.node_sets["clamp"].nodes)
    md = compute_modal_data(back, hw, n_modes=modal.n_eigenmodes, zeta=0.0, residual=True)
    assert md.n_body_modes == 6 and md.n_rigid == modal.n_rigid == 2 * len(hw.engines) + 6
    assert np.all(md.omega[:md.n_rigid] == 0.0)
    el = slice(md.n_rigid, None)
    # each frequency to 1e-9 of itself (measured 1.0e-10 Abaqus SI, 1.9e-10 Nastran in-lbf-s).
    # gamma and R_res to 1e-8 (measured 0.7e-9 and 2.0e-9 in SI, 1.6e-9 and 5.8e-9 in in-lbf-s):
    # the free solve itself moves that much when its input moves by one ulp (the Abaqus SI file
    # gives bit-identical M and K; only the patch weights, renormalised on reading, move by
    # 2.8e-17), as the 8 zero eigenvalues dominate the shift-invert operator by 1e6 over the
    # elastic ones.  The clamped round trip (test_import_roundtrip) holds 1e-9 on all three.
    eig = slice(md.n_rigid, md.n_eigenmodes)
    assert np.max(np.abs(md.omega[eig] - modal.omega[eig]) / modal.omega[eig]) < 1e-9
    # the gimbal residual vectors (SPEC 4.6) are static shapes orthogonalised against the modes: they
    # take the modes' sensitivity too (measured 3.4e-9 Nastran in-lbf-s, 1.8e-9 Abaqus SI), to 1e-8
    rv = slice(md.n_eigenmodes, None)
    assert md.n_residual_vectors == modal.n_residual_vectors > 0
    assert np.max(np.abs(md.omega[rv] - modal.omega[rv]) / modal.omega[rv]) < 1e-8
    s = np.sign(np.sum(md.gamma[el] * modal.gamma[el], axis=1))
    assert np.abs(s[:, None] * md.gamma[el] - modal.gamma[el]).max() / np.abs(modal.gamma[el]).max() < 1e-8
    assert np.abs(md.R_res - modal.R_res).max() / np.abs(modal.R_res).max() < 1e-8
    # the .npz keeps the boundary; a clamped case refuses it by name
    path = save_mesh(back, tmp_path / "model.npz")
    assert imported_structure(path, hw).provenance["boundary"] == "free"
    with pytest.raises(ValidationError, match=r"structure.boundary.*clamped.*imported free"):
        imported_structure(path, load_case("single-engine").hardware)


# -- bad input ---------------------------------------------------------------------------------

@pytest.fixture(scope="module")
def coarse():
    hw = free_single_engine()
    return hw, build_structure(hw, maxh=0.3)


def _patch_dilatation(mesh, avoid):
    """Dilatation v of the 40 nodes nearest the centroid (outside ``avoid``): no rigid-body part."""
    free = np.setdiff1d(np.arange(mesh.n_nodes), avoid)
    patch = free[np.argsort(np.linalg.norm(mesh.nodes[free] - mesh.nodes[free].mean(axis=0), axis=1))[:40]]
    v = np.zeros(mesh.nodes.shape)
    v[patch] = mesh.nodes[patch] - mesh.nodes[patch].mean(axis=0)
    return v.ravel()


def _rank_one(K, a, c):
    """K + c a a^T, sparse."""
    i = np.flatnonzero(a)
    return (K + sp.csr_matrix((c * np.outer(a[i], a[i]).ravel(), (np.repeat(i, i.size), np.tile(i, i.size))),
                              shape=K.shape)).tocsr()


def _mechanism(K, v):
    """K - (K v)(K v)^T / (v^T K v): still positive semi-definite and free of rigid-body stiffness
    (K r = 0 gives (K v)^T r = 0), with v one more null vector: a mechanism."""
    Kv = K @ v
    return _rank_one(K, Kv, -1.0 / float(v @ Kv))


def _export(mesh, d, boundary):
    write_nastran(mesh, d, units="in-lbf-s", boundary=boundary)
    return d / "interface.toml"


def _assert_refused(mesh, tmp_path, boundary, bad_stiffness, match):
    """Export ``mesh`` with ``boundary``, replace its K (in-lbf-s) by ``bad_stiffness(K, v)`` (``v``: the
    interface patch's dilatation) and expect the import to refuse it with ``match``."""
    iface = _export(mesh, tmp_path, boundary)
    u = unit_system("in-lbf-s")
    K = mesh.K / u.f_K
    Kbad = bad_stiffness(K, _patch_dilatation(mesh, mesh.node_sets["clamp"].nodes))
    _write_op4(tmp_path / "model.op4", gset_matrix(mesh.M / u.f_m), gset_matrix(Kbad))
    with pytest.raises(ValidationError, match=match):
        import_model(iface)


def test_free_mechanism_is_refused(coarse, tmp_path):
    _assert_refused(coarse[1], tmp_path, "free", _mechanism,
                    r"exactly the 6 rigid-body zero-frequency modes; this K has 7.*mechanism")


def test_clamped_mechanism_is_refused(coarse, tmp_path):
    _assert_refused(coarse[1], tmp_path, "clamped", _mechanism,
                    r"clamped stiffness is singular \(1 zero-frequency mode\(s\).*mechanism")


def test_free_indefinite_is_refused(coarse, tmp_path):
    def indefinite(K, v):                        # v^T K_bad v = -v^T K v
        return _rank_one(K, v, -2.0 * float(v @ (K @ v)) / float(v @ v) ** 2)
    _assert_refused(coarse[1], tmp_path, "free", indefinite, r"has 1 negative eigenvalue\(s\) \(indefinite K\)")


def test_free_interface_names_no_clamp(coarse, tmp_path):
    _, mesh = coarse
    iface = _export(mesh, tmp_path, "free")
    text = iface.read_text()
    iface.write_text(text.replace("[vehicle_interface]", "[clamp]"))
    with pytest.raises(ValidationError, match=r"clamp: a free model takes \[vehicle_interface\], not \[clamp\]"):
        import_model(iface)
    iface.write_text(text.replace('boundary = "free"', 'boundary = "clamped"'))
    with pytest.raises(ValidationError, match=r"vehicle_interface: a clamped model takes \[clamp\]"):
        import_model(iface)
    iface.write_text(text.replace('boundary = "free"', 'boundary = "floating"'))
    with pytest.raises(ValidationError, match=r"boundary: expected one of \['clamped', 'free'\]"):
        import_model(iface)


@pytest.mark.slow
def test_core_stage_flight_imported_verifies_like_native(tmp_path):
    """The embedded free-free case exported (``masv export`` writes ``boundary = "free"``),
    imported in in-lbf-s on the fly and verified quick: the same checks with the same verdicts
    as natively, elastic modes to 1e-9 of the lowest."""
    from verification.baseline import store_baseline
    from verification.cli import main
    from verification.runner import run_case

    from .import_helpers import imported_case_file
    from .test_import_case import _elastic_modes_agree, _same_checks

    name = "core-stage-flight"
    maxh = load_case(name).settings(True).maxh
    assert main(["export", "nastran", "--case", name, "--maxh", str(maxh), "--units", "in-lbf-s",
                 "-o", str(tmp_path / "model")]) == 0
    assert 'boundary = "free"' in (tmp_path / "model" / "interface.toml").read_text()
    case = imported_case_file(name, tmp_path / "model" / "interface.toml", tmp_path / "case.toml", quick=True)
    assert case.hardware.boundary == "free" and case.hardware.payload is not None
    native = run_case(load_case(name), quick=True)
    store_baseline(case, True, native.settings["baseline_values"], tmp_path / "baselines")
    imported = run_case(case, quick=True, baselines=(tmp_path / "baselines",))
    _elastic_modes_agree(native, imported)
    assert _same_checks(native, imported) >= 100
    assert imported.passed == native.passed
