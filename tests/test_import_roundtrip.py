"""Round trips: every embedded FE model exported to Nastran (bulk + OP4) and Abaqus (.inp + .mtx),
in SI and in in-lbf-s, and imported again gives the same M and K (1e-12 relative), the same
nodes, elements and patches, and the native run's modes (frequencies, gamma, residual flexibility)
to 1e-9 relative.  Coarse meshes (maxh) for speed."""
import numpy as np
import pytest

from fem_models.io.assemble import import_model
from fem_models.io.writers import write_abaqus, write_nastran
from fem_models.mesh import load_mesh, save_mesh
from fem_models.modes import compute_modal_data
from fem_models.structures import build_structure
from verification.cases import load_case

# core-stage-hotfire has the FE model of core-stage-ambient (it differs in thrust only, checked
# below), so the two embedded FE models are those of single-engine and core-stage-ambient.
CASES = {"single-engine": 0.2, "core-stage-ambient": 0.6}
N_ELASTIC = 12


def _rel(A, B):
    return abs(A - B).max() / abs(B).max()


@pytest.fixture(scope="module", params=[pytest.param(c, marks=pytest.mark.slow) if c.startswith("core-stage") else c
                                        for c in sorted(CASES)])
def native(request):
    hw = load_case(request.param).hardware
    mesh = build_structure(hw, maxh=CASES[request.param])
    modal = compute_modal_data(mesh, hw, n_modes=2 * len(hw.engines) + N_ELASTIC, zeta=0.0, residual=True)
    return request.param, hw, mesh, modal


@pytest.mark.parametrize("units", ["SI", "in-lbf-s"])
@pytest.mark.parametrize("fmt", ["nastran", "abaqus"])
def test_round_trip(native, fmt, units, tmp_path):
    name, hw, mesh, modal = native
    (write_nastran if fmt == "nastran" else write_abaqus)(mesh, tmp_path, units=units)
    back = import_model(tmp_path / "interface.toml", hardware=hw)
    assert _rel(back.M, mesh.M) < 1e-12 and _rel(back.K, mesh.K) < 1e-12
    assert np.abs(back.nodes - mesh.nodes).max() < 1e-12 * np.abs(mesh.nodes).max()
    assert {k: v.tolist() for k, v in back.elements.items()} == {k: v.tolist() for k, v in mesh.elements.items()}
    assert sorted(back.node_sets) == sorted(mesh.node_sets)
    for k, ns in mesh.node_sets.items():
        assert np.array_equal(back.node_sets[k].nodes, ns.nodes)
        assert np.abs(back.node_sets[k].weights - ns.weights).max() < 1e-15
    assert back.material.E == pytest.approx(mesh.material.E, rel=1e-12)  # 16-character MAT1 fields
    assert back.material.rho == pytest.approx(mesh.material.rho, rel=1e-12)  # 16-character MAT1 fields
    # the written file carries the same mesh as the native one (the .npz a case names)
    again = load_mesh(save_mesh(back, tmp_path / "model.npz"))
    assert _rel(again.K, back.K) == 0.0
    md = compute_modal_data(again, hw, n_modes=modal.n_eigenmodes, zeta=0.0, residual=True)
    el = modal.omega > 1e-3
    eig = el & (np.arange(modal.n_modes) < modal.n_eigenmodes)
    assert np.abs(md.omega[eig] - modal.omega[eig]).max() / modal.omega[el].min() < 1e-9
    # mode shapes have arbitrary signs: compare gamma row by row up to sign
    s = np.sign(np.sum(md.gamma * modal.gamma, axis=1))
    s[s == 0] = 1
    g_el = modal.gamma[el]
    assert np.abs(s[eig, None] * md.gamma[eig] - modal.gamma[eig]).max() / np.abs(g_el).max() < 1e-9
    # the gimbal residual vectors (SPEC 4.6), static shapes orthogonalised against the modes, take
    # their sensitivity too: to 1e-8 (measured 1.5e-10 / 0.075 = 2.0e-9 on the core stage)
    assert np.abs(md.omega[~eig & el] / modal.omega[~eig & el] - 1).max() < 1e-8
    assert np.abs(s[el, None] * md.gamma[el] - g_el).max() / np.abs(g_el).max() < 1e-8
    # the whole stroke compliance to 1e-9; R_res, the part neither the modes nor the gimbal residual
    # vectors carry, is a difference of it and loses a digit (measured 1.0e-9 and 1.2e-9 of itself)
    C = md.R_res + md.gamma[el].T @ (md.gamma[el] / md.omega[el, None] ** 2)
    C_ref = modal.R_res + modal.gamma[el].T @ (modal.gamma[el] / modal.omega[el, None] ** 2)
    assert np.abs(C - C_ref).max() / np.abs(C_ref).max() < 1e-9
    assert np.abs(md.R_res - modal.R_res).max() / np.abs(modal.R_res).max() < 1e-8


@pytest.mark.slow
def test_hotfire_has_the_ambient_structure():
    a, h = load_case("core-stage-ambient").hardware, load_case("core-stage-hotfire").hardware
    assert a.structure == h.structure
    assert [(e.name, tuple(e.gimbal)) for e in a.engines] == [(e.name, tuple(e.gimbal)) for e in h.engines]
    assert [(x.name, tuple(x.structure_point)) for x in a.actuators] == [(x.name, tuple(x.structure_point)) for x in h.actuators]


@pytest.mark.slow
def test_imported_structure_checks_the_hardware(tmp_path):
    from fem_models.io.assemble import imported_structure
    from masv.validation import ValidationError
    hw = load_case("single-engine").hardware
    mesh = build_structure(hw, maxh=0.3)
    write_abaqus(mesh, tmp_path, units="mm-N-s")
    path = save_mesh(import_model(tmp_path / "interface.toml"), tmp_path / "model.npz")
    back = imported_structure(path, hw)
    assert abs(back.K - mesh.K).max() <= 1e-12 * abs(mesh.K).max()
    other = load_case("core-stage-ambient").hardware          # engines E1..E4, other actuators
    with pytest.raises(ValidationError, match=r"model.npz:node_sets\[gimbal:.*missing patch"):
        imported_structure(path, other)
