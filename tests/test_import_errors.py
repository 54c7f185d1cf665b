"""Bad input gets a clear error naming the field and what was expected (and exit code 2 from
the command line): grids not in the model, DoF maps that do not match the matrices,
non-symmetric or indefinite K, a missing unit system, unsupported element types and DoF."""
import re

import numpy as np
import pytest
import scipy.sparse as sp

from fem_models.io.assemble import import_model
from fem_models.io.interface import load_interface
from fem_models.io.units import INCH, LBF, unit_system
from fem_models.io.writers import gset_matrix, write_abaqus, write_nastran
from fem_models.structures import build_structure
from masv.validation import ValidationError
from verification.cases import load_case
from verification.cli import main


@pytest.fixture(scope="module")
def exported(tmp_path_factory):
    hw = load_case("single-engine").hardware
    mesh = build_structure(hw, maxh=0.3)
    d = tmp_path_factory.mktemp("nastran")
    write_nastran(mesh, d, units="in-lbf-s")
    a = tmp_path_factory.mktemp("abaqus")
    write_abaqus(mesh, a)
    return mesh, hw, d, a


def _copy(src, dst, edit=None):
    for p in src.iterdir():
        (dst / p.name).write_bytes(p.read_bytes())
    if edit:
        for name, fn in edit.items():
            (dst / name).write_text(fn((dst / name).read_text()))
    return dst / "interface.toml"


def _write_op4(path, M, K):
    from fem_models.io._pyyeti import nastran
    nastran()[2].write(str(path), {"MGG": M, "KGG": K}, sparse="bigmat")


def test_unit_factors_are_the_published_ones():
    u = unit_system("in-lbf-s")
    assert u.f_m == pytest.approx(175.126835, rel=1e-8)        # kg per lbf s^2/in (NIST SP 811)
    assert u.f_E == pytest.approx(6894.757293, rel=1e-9)        # Pa per psi
    assert INCH == 0.0254 and LBF == pytest.approx(0.45359237 * 9.80665, rel=1e-15)
    assert unit_system("mm-N-s").f_m == pytest.approx(1000.0)   # tonne
    assert unit_system("ft-lbf-s").f_m == pytest.approx(14.5939029, rel=1e-8)   # slug


def test_missing_unit_system(exported, tmp_path):
    iface = _copy(exported[2], tmp_path, {"interface.toml": lambda s: s.replace('units = "in-lbf-s"\n', "")})
    with pytest.raises(ValidationError, match=r"units: missing: the model's unit system is required"):
        load_interface(iface)


def test_unknown_unit_system(exported, tmp_path):
    iface = _copy(exported[2], tmp_path, {"interface.toml": lambda s: s.replace('"in-lbf-s"', '"furlong"')})
    with pytest.raises(ValidationError, match=r"units: unknown unit system 'furlong'; supported"):
        load_interface(iface)


def test_grids_not_in_the_model(exported, tmp_path):
    iface = _copy(exported[2], tmp_path, {"interface.toml": lambda s: s.replace("[clamp]\ngrids = [", "[clamp]\ngrids = [999999, ", 1)})
    text = iface.read_text()
    iface.write_text(re.sub(r"(\[clamp\]\ngrids = \[.*\]\nweights = )\[[^\]]*\]", r'\1"uniform"', text))
    with pytest.raises(ValidationError, match=r"clamp: 1 grids named in the interface are not in the model: \[999999\]"):
        import_model(iface)


def test_dof_map_that_does_not_match(exported, tmp_path):
    mesh = exported[0]
    iface = _copy(exported[2], tmp_path)
    n = mesh.n_dofs - 3                       # one grid short
    _write_op4(tmp_path / "model.op4", gset_matrix(mesh.M[:n, :n]), gset_matrix(mesh.K[:n, :n]))
    with pytest.raises(ValidationError, match=r"DoF map does not match the matrices"):
        import_model(iface)


def test_permuted_nodes_break_the_rigid_body_check(exported, tmp_path):
    """Coordinates of two grids swapped in the bulk data: the matrices no longer belong to the
    grids, which the rigid-body residual of K detects."""
    iface = _copy(exported[2], tmp_path)
    lines = (tmp_path / "model.bdf").read_text().splitlines(True)
    i = next(k for k, l in enumerate(lines) if l.startswith("GRID*                  1 "))
    j = next(k for k, l in enumerate(lines) if l.startswith("GRID*                  9 "))
    for a, b in ((i, j), (i + 1, j + 1)):
        la, lb = lines[a], lines[b]
        lines[a], lines[b] = la[:40] + lb[40:] if a == i else lb, lb[:40] + la[40:] if a == i else la
    (tmp_path / "model.bdf").write_text("".join(lines))
    with pytest.raises(ValidationError, match=r"stiffness resists a rigid-body motion.*DoF map does not match"):
        import_model(iface)


def test_non_symmetric_stiffness(exported, tmp_path):
    mesh = exported[0]
    iface = _copy(exported[2], tmp_path)
    u = unit_system("in-lbf-s")
    K = (mesh.K / u.f_K).tolil()
    K[0, 5] += 1e-3 * abs(K[0, 0])
    _write_op4(tmp_path / "model.op4", gset_matrix(mesh.M / u.f_m), gset_matrix(K.tocsr()))
    with pytest.raises(ValidationError, match=r"^K: expected a symmetric matrix"):
        import_model(iface)


def test_indefinite_stiffness(exported, tmp_path):
    """K - c v v^T with v the dilatation of a patch S of 40 unclamped nodes about its centroid
    (v_i = x_i - x_S on S, 0 elsewhere: no rigid-body component, sum v_i = 0 and
    sum d_i x v_i = 0), c twice the Rayleigh quotient of v: still symmetric with a positive
    diagonal and free of rigid-body stiffness, but v^T K_bad v = -v^T K v < 0, indefinite.
    (The patch keeps K_bad sparse: a dilatation of the whole mesh made it dense and the check's
    sparse LU took 40 s.)"""
    mesh = exported[0]
    iface = _copy(exported[2], tmp_path)
    u = unit_system("in-lbf-s")
    K = mesh.K / u.f_K
    free = np.setdiff1d(np.arange(len(mesh.nodes)), mesh.node_sets["clamp"].nodes)
    patch = free[np.argsort(np.linalg.norm(mesh.nodes[free] - mesh.nodes[free].mean(axis=0), axis=1))[:40]]
    v = np.zeros(mesh.nodes.shape)
    v[patch] = mesh.nodes[patch] - mesh.nodes[patch].mean(axis=0)
    v = v.ravel()
    c = 2.0 * float(v @ (K @ v)) / float(v @ v) ** 2
    dofs = np.flatnonzero(v)
    Kbad = (K - sp.csr_matrix((np.outer(c * v[dofs], v[dofs]).ravel(),
                               (np.repeat(dofs, dofs.size), np.tile(dofs, dofs.size))), shape=K.shape)).tocsr()
    assert float(v @ (Kbad @ v)) < 0
    _write_op4(tmp_path / "model.op4", gset_matrix(mesh.M / u.f_m), gset_matrix(Kbad))
    with pytest.raises(ValidationError, match=r"clamped K has 1 negative eigenvalue\(s\) \(indefinite K\)"):
        import_model(iface)


def test_rotational_dof_with_stiffness_are_refused(exported, tmp_path):
    mesh = exported[0]
    iface = _copy(exported[2], tmp_path)
    u = unit_system("in-lbf-s")
    K6 = gset_matrix(mesh.K / u.f_K).tolil()
    K6[3, 3] = 1.0                          # grid 1, component 4 (a rotation) gets stiffness
    _write_op4(tmp_path / "model.op4", gset_matrix(mesh.M / u.f_m), K6.tocsr())
    with pytest.raises(ValidationError, match=r"rotational DoF \(grid 1 component 4.*only 3-DoF solid models"):
        import_model(iface)


def test_patch_off_the_hardware_point(exported, tmp_path):
    """The first node of the gimbal patch given three times its weight: the weighted centroid
    leaves the hardware's gimbal point, which the import names."""
    hw = exported[1]
    iface = _copy(exported[2], tmp_path)
    text = iface.read_text()
    m = re.search(r"\[\[gimbal\]\]\nengine = \"E1\"\ngrids = \[.*\]\nweights = \[([^,\]]*)", text)
    w0 = float(m.group(1))
    iface.write_text(text[:m.start(1)] + repr(3 * w0) + text[m.end(1):])
    import_model(tmp_path / "interface.toml")                 # without hardware: a valid mesh
    with pytest.raises(ValidationError, match=r"node_sets\[gimbal:E1\]: attach point off the structure"):
        import_model(iface, hardware=hw)


def test_abaqus_unsupported_element(exported, tmp_path):
    iface = _copy(exported[3], tmp_path, {"model.inp": lambda s: s.replace("TYPE=C3D10", "TYPE=C3D8")})
    with pytest.raises(ValidationError, match=r"model.inp:\d+: element type 'C3D8' not supported"):
        import_model(iface)


def test_cli_bad_interface_exits_2(exported, tmp_path, capsys):
    iface = _copy(exported[2], tmp_path, {"interface.toml": lambda s: s.replace('units = "in-lbf-s"\n', "")})
    rc = main(["import", "nastran", "--interface", str(iface), "-o", str(tmp_path / "m.npz")])
    assert rc == 2
    assert "units: missing" in capsys.readouterr().err
    assert not (tmp_path / "m.npz").exists()


def test_cli_import_writes_the_mesh(exported, tmp_path, capsys):
    from fem_models.mesh import load_mesh
    iface = _copy(exported[3], tmp_path)
    rc = main(["import", "abaqus", "--interface", str(iface), "-o", str(tmp_path / "m.npz")])
    assert rc == 0
    m = load_mesh(tmp_path / "m.npz")
    assert abs(m.K - exported[0].K).max() == 0.0 and sorted(m.node_sets) == sorted(exported[0].node_sets)


@pytest.mark.parametrize("out,phrase", [
    ("interface.toml", r"expected a \.npz file name"),
    ("model.bdf", r"expected a \.npz file name"),
    ("user.npz", r"exists and was not written by masv"),
    (".", r"is a directory"),
])
def test_cli_import_never_replaces_an_input_or_a_users_file(exported, tmp_path, capsys, out, phrase):
    """``-o`` naming the interface, the bulk data, a folder or a user's file: refused before the
    import, exit 2, every file as it was."""
    iface = _copy(exported[2], tmp_path)
    (tmp_path / "user.npz").write_text("a user's file")
    before = {p.name: p.read_bytes() for p in tmp_path.iterdir() if p.is_file()}
    rc = main(["import", "nastran", "--interface", str(iface), "-o", str(tmp_path / out)])
    assert rc == 2
    assert re.search(phrase, capsys.readouterr().err)
    assert {p.name: p.read_bytes() for p in tmp_path.iterdir() if p.is_file()} == before


def test_cli_import_replaces_its_own_file(exported, tmp_path):
    iface = _copy(exported[2], tmp_path)
    out = tmp_path / "m.npz"
    assert main(["import", "nastran", "--interface", str(iface), "-o", str(out)]) == 0
    assert main(["import", "nastran", "--interface", str(iface), "-o", str(out)]) == 0
