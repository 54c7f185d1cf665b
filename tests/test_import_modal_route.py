"""The modal route: modes given beside the matrices go straight into MASV, and V13
compares them with the project's modes of the same matrices.

The "Nastran" modes are written with the project's OP4 writer from a known model: the exported
single-engine structure with its rigid engine, solved by a shift-invert Lanczos with another shift
and another start vector than the project's (an independent solve of the same matrix pair), in
in-lbf-s, with the gimbal angles on scalar points.  Read from the pyYeti NAS2CAM files too."""
import types
from pathlib import Path

import numpy as np
import pytest
import scipy.sparse as sp

from fem_models.io.assemble import import_model, imported_structure
from fem_models.io.modal import imported_modal_data, read_op4_modes
from fem_models.io.writers import write_nastran
from fem_models.modes import compute_modal_data
from fem_models.structures import build_structure
from fem_models.system import assemble_system
from masv.validation import ValidationError
from verification.cases import load_case
from verification.checks import CaseResult
from verification.formulations import build_masv_model
from verification.suite import modal_route

from .import_helpers import add_modes, imported_case_file

DATA = Path(__file__).parent / "data"


@pytest.fixture(scope="module")
def known(tmp_path_factory):
    hw = load_case("single-engine").hardware
    d = tmp_path_factory.mktemp("modal")
    write_nastran(build_structure(hw, maxh=0.3), d, units="in-lbf-s")
    system = assemble_system(import_model(d / "interface.toml", hardware=hw), hw)
    return hw, d, system


def test_imported_modes_give_the_projects_modal_data(known):
    hw, d, system = known
    path = add_modes(d, system, 16, units="in-lbf-s")
    md, w2, V, info = imported_modal_data(system, path)
    ref = compute_modal_data(system, n_modes=16, zeta=0.0)
    assert info["constraint_residual"] < 1e-12 and info["orthonormality"] < 1e-10
    el = ref.omega > 0
    eig = np.arange(ref.n_modes) < ref.n_eigenmodes
    assert md.n_residual_vectors == ref.n_residual_vectors > 0
    assert np.array_equal(md.omega[~el], ref.omega[~el])                 # exact gimbal null space
    assert np.abs(md.omega[el & eig] - ref.omega[el & eig]).max() / ref.omega[el].min() < 1e-9
    # the gimbal residual vectors (SPEC 4.6) come from the same static shapes of the same model
    assert np.abs(md.omega[~eig] / ref.omega[~eig] - 1).max() < 1e-9
    s = np.sign(np.sum(md.gamma * ref.gamma, axis=1))
    s[s == 0] = 1
    assert np.abs(s[:, None] * md.gamma - ref.gamma).max() / np.abs(ref.gamma).max() < 1e-9
    assert np.abs(md.R_res - ref.R_res).max() / np.abs(ref.R_res).max() < 1e-8
    # with the gimbal rotation's static shapes in the basis, no gimbal compliance is left over
    e = ref.engines[0]
    S_modal = e.psi_tilde[:, el] @ (ref.gamma[el] / ref.omega[el, None] ** 2)
    assert max(np.abs(md.S_res).max(), np.abs(ref.S_res).max()) < 1e-8 * np.abs(S_modal).max()


def _v13(hw_case_path, tmp_path):
    from verification.formulations import damped

    case = imported_case_file("single-engine", hw_case_path, tmp_path / "case.toml", quick=True)
    st = case.settings(True)
    hw = case.hardware
    system = assemble_system(imported_structure(hw.structure.file, hw), hw)
    modal = compute_modal_data(system, hw, n_modes=2 + st.fem_modes, zeta=0.0)
    _, modal = damped(modal, hw, st)                   # the case's structural damping, as formulations.build
    f = types.SimpleNamespace(hardware=hw, system=system, settings=st, modal=modal,
                              masv=build_masv_model(modal, hw, st))
    res = CaseResult("x")
    modal_route.v13(f, res)
    return res


def test_v13_passes_on_the_same_matrices(known, tmp_path):
    hw, d, system = known
    res = _v13(add_modes(d, system, 2 + load_case("single-engine").settings(True).fem_modes, units="in-lbf-s"), tmp_path)
    v13 = [c for c in res.checks if c.id == "V13"]
    assert len(v13) == 5 and all(c.passed for c in v13), [(c.quantity, c.error) for c in v13]


def test_v13_fails_for_modes_of_another_stiffness(known, tmp_path):
    """Modes of K x 1.0004 (a 0.04 % stiffer material): the same shapes, every frequency higher by
    sqrt(1.0004) - 1 = 2e-4, beyond V13_FREQ_REL; the MAC check still passes."""
    hw, d, system = known
    res = _v13(add_modes(d, system, 26, units="in-lbf-s", scale_E=1.0004), tmp_path)
    freq = next(c for c in res.checks if c.quantity.startswith("elastic frequencies"))
    assert not freq.passed and freq.error == pytest.approx(np.sqrt(1.0004) - 1, rel=1e-6)
    mac = next(c for c in res.checks if c.quantity.startswith("least MAC"))
    assert mac.passed
    # MASV's exact residual comes from the matrices (not the modes), so its static compliance stays
    # exact: the pendulum frequencies move far less than the modes' 2e-4
    masv = [c for c in res.checks if c.quantity.startswith("MASV")]
    assert len(masv) == 2 and all(c.error < 2e-4 / 20 for c in masv)


def test_bad_modal_files(known):
    hw, d, system = known
    with pytest.raises(ValidationError, match="not M-orthonormal"):
        imported_modal_data(system, add_modes(d, system, 10, units="in-lbf-s", scale_phi=1.01))
    with pytest.raises(ValidationError, match=r"gimbal\[0\].angle_points"):
        imported_modal_data(system, add_modes(d, system, 10, units="in-lbf-s", angle_points=False))
    # the modes written in SI but the interface says in-lbf-s: not normalised in this mass matrix
    path = add_modes(d, system, 10, units="SI")
    with pytest.raises(ValidationError, match="not M-orthonormal"):
        imported_modal_data(system, path)


def test_v13_not_applicable_without_modes(known, tmp_path):
    hw, d, system = known
    res = _v13(d / "interface.toml", tmp_path)
    assert not [c for c in res.checks if c.id == "V13"]
    assert any(f.check_id == "V13" and "not applicable" in f.text for f in res.findings)


def test_nastran_written_phg_and_eigenvalues():
    """PHG + LAMBDA of pyYeti's with_se NAS2CAM run with the USET g-set map: the eigenvalues of
    the f06 (with_se.out lines 1673-1691, typed in) and one row per g-set DoF."""
    m = read_op4_modes(DATA / "with_se_nas2cam.op4", DATA / "with_se_nas2cam.op2", "g")
    assert m.phi.shape == (162, 16) and m.dof.shape == (162, 2)
    f06 = [1.139319e2, 1.233462e2, 1.367358e2, 4.638551e2, 1.948963e3, 1.950202e3, 4.637442e3, 4.761990e3,
           7.858911e3, 8.639394e3]
    assert np.allclose(m.lam[6:], f06, rtol=5e-7)
    assert np.all(np.abs(m.lam[:6]) < 2e-8)                             # six rigid-body modes (free-free)
    with pytest.raises(ValidationError, match="model.modes_dofmap.*do not belong together"):
        read_op4_modes(DATA / "with_se_nas2cam.op4", DATA / "no_se_nas2cam.op2", "g")
    assert sp.issparse(sp.csr_matrix(m.phi))
