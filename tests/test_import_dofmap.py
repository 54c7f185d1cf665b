"""DoF maps of OP4 matrices (USET / EQEXIN tables of an OP2, or a grid,component CSV).

Real files: pyYeti's Nastran-written NAS2CAM outputs (``tests/data/README.md``): the maps are
checked against what the bulk data and the f06 document (grid ids, 6 components per grid, the
size of the PHG Nastran wrote beside them).  Round trip: an a-set of translations in a shuffled
order with its CSV map gives back the native matrices exactly; wrong maps give clear errors."""
import re
from pathlib import Path

import numpy as np
import pytest
import scipy.sparse as sp

from fem_models.io.assemble import import_model
from fem_models.io.dofmap import read_dof_map, solid_translations
from fem_models.io.op4 import write_bigmat
from fem_models.io.writers import write_nastran
from fem_models.structures import build_structure
from masv.validation import ValidationError
from verification.cases import load_case

DATA = Path(__file__).parent / "data"


def _grid_ids(blk: Path) -> list:
    """GRID ids as the bulk data lists them (free or fixed field), read with a regular expression."""
    ids = []
    for ln in blk.read_text().splitlines():
        if ln.startswith("GRID"):
            ids.append(int(re.split(r"[,\s]+", ln[4:].lstrip(" ,*"))[0]) if "," in ln else int(ln[8:16]))
    return sorted(ids)


def test_uset_of_a_model_without_superelements():
    m = read_dof_map(DATA / "no_se_nas2cam.op2", "g")
    assert _grid_ids(DATA / "no_se.dat") == [1, 2]                  # GRID 1, GRID 2 of no_se.dat
    assert m.grid.tolist() == [1] * 6 + [2] * 6 and m.comp.tolist() == [1, 2, 3, 4, 5, 6] * 2
    assert "USET" in m.source


def test_uset_g_set_matches_the_phg_nastran_wrote():
    from fem_models.io.op4 import read
    g = read_dof_map(DATA / "with_se_nas2cam.op2", "g")
    a = read_dof_map(DATA / "with_se_nas2cam.op2", "a")
    mats = read(DATA / "with_se_nas2cam.op4")
    assert mats["phg"].shape[0] == g.size                            # the residual's g-set modes
    # the a-set is a subset of the g-set, in g-set order
    gk = list(zip(g.grid.tolist(), g.comp.tolist()))
    ak = list(zip(a.grid.tolist(), a.comp.tolist()))
    assert set(ak) < set(gk) and ak == [k for k in gk if k in set(ak)]
    # the eigenvalues beside them: those of the f06 (with_se.out, lines 1673-1691; typed in)
    f06 = [1.139319e2, 1.233462e2, 1.367358e2, 4.638551e2, 1.948963e3, 1.950202e3, 4.637442e3, 4.761990e3,
           7.858911e3, 8.639394e3]
    lam = np.asarray(sp.csr_matrix(mats["lambda"]).toarray()).ravel()
    assert lam.size == 16
    assert np.allclose(lam[6:], f06, rtol=5e-7)


def test_eqexin_maps_the_g_set_of_the_bulk_grids():
    m = read_dof_map(DATA / "inboard.op2", "g")
    grids = sorted(set(m.grid[m.comp > 0].tolist()))
    assert grids == _grid_ids(DATA / "inboard.blk")
    for g in grids:
        assert sorted(m.comp[m.grid == g].tolist()) == [1, 2, 3, 4, 5, 6]
    with pytest.raises(ValidationError, match=r"model.dofmap_set.*EQEXIN but no USET"):
        read_dof_map(DATA / "inboard.op2", "a")


@pytest.fixture(scope="module")
def exported(tmp_path_factory):
    hw = load_case("single-engine").hardware
    mesh = build_structure(hw, maxh=0.3)
    d = tmp_path_factory.mktemp("aset")
    write_nastran(mesh, d, units="in-lbf-s")
    return hw, mesh, d


def _aset(mesh, d, perm_seed=3, swap=False, drop=0):
    """An a-set of translations in a shuffled grid order, with its CSV map, into ``d``."""
    from fem_models.io.units import unit_system
    u = unit_system("in-lbf-s")
    n = mesh.n_nodes
    order = np.random.default_rng(perm_seed).permutation(n)
    rows = (3 * order[:, None] + np.arange(3)).ravel()               # new row k <- mesh DoF rows[k]
    P = sp.csr_matrix((np.ones(rows.size), (np.arange(rows.size), rows)), shape=(rows.size, 3 * n))
    M, K = P @ (mesh.M / u.f_m) @ P.T, P @ (mesh.K / u.f_K) @ P.T
    grid = np.repeat(order + 1, 3)
    comp = np.tile([1, 2, 3], n)
    if swap:                                                         # two grids' labels exchanged
        grid[:3], grid[3:6] = grid[3:6].copy(), grid[:3].copy()
    if drop:
        keep = np.arange(rows.size) >= drop
        M, K, grid, comp = M[keep][:, keep], K[keep][:, keep], grid[keep], comp[keep]
    write_bigmat(d / "aset.op4", {"MAA": (M, 6), "KAA": (K, 6)})
    (d / "aset.csv").write_text("grid,component\n" + "".join(f"{g},{c}\n" for g, c in zip(grid, comp)))
    text = (d / "interface.toml").read_text()
    text = text.replace('matrices = "model.op4"\nmass = "MGG"\nstiffness = "KGG"',
                        'matrices = "aset.op4"\nmass = "MAA"\nstiffness = "KAA"\ndofmap = "aset.csv"')
    (d / "aset.toml").write_text(text)
    return d / "aset.toml"


def test_shuffled_a_set_with_its_map_gives_the_native_matrices(exported):
    hw, mesh, d = exported
    back = import_model(_aset(mesh, d), hardware=hw)
    assert abs(back.M - mesh.M).max() <= 1e-14 * abs(mesh.M).max()
    assert abs(back.K - mesh.K).max() <= 1e-14 * abs(mesh.K).max()
    assert "aset.csv" in back.provenance["dof_map"]


def test_a_wrong_map_is_caught(exported):
    hw, mesh, d = exported
    # two grids exchanged: the stiffness then resists a rigid motion
    with pytest.raises(ValidationError, match=r"model.stiffness.*rigid-body motion"):
        import_model(_aset(mesh, d, swap=True), hardware=hw)
    # a translation missing: not the whole structure
    with pytest.raises(ValidationError, match=r"model.dofmap.*lacks 1 translations"):
        import_model(_aset(mesh, d, drop=1), hardware=hw)


def test_map_and_matrices_of_different_sizes(exported):
    hw, mesh, d = exported
    _aset(mesh, d)
    lines = (d / "aset.csv").read_text().splitlines()
    (d / "aset.csv").write_text("\n".join(lines[:-1]) + "\n")
    with pytest.raises(ValidationError, match=r"model.dofmap.*has \d+ rows, the matrices are"):
        import_model(d / "aset.toml", hardware=hw)


def test_bad_map_files(tmp_path):
    p = tmp_path / "m.csv"
    for text, msg in (("node,dof\n1,1\n", "header 'grid,component'"), ("grid,component\n1,x\n", "line 2"),
                      ("grid,component\n1,7\n", "component 7"), ("grid,component\n1,1\n1,1\n", "appears 2 times")):
        p.write_text(text)
        with pytest.raises(ValidationError, match=msg) as e:
            read_dof_map(p)
        assert e.value.field.startswith("model.dofmap")
    with pytest.raises(ValidationError, match="not found"):
        read_dof_map(tmp_path / "none.op2")
    with pytest.raises(ValidationError, match="Nastran sets"):
        read_dof_map(DATA / "no_se_nas2cam.op2", "z")
    with pytest.raises(ValidationError, match="OP2.*CSV"):
        (tmp_path / "m.txt").write_text("")
        read_dof_map(tmp_path / "m.txt")


def test_rotations_with_stiffness_are_refused():
    ids = np.array([1, 2])
    m = read_dof_map(DATA / "no_se_nas2cam.op2", "g")
    K = sp.identity(12, format="csr")
    with pytest.raises(ValidationError, match="grid 1 component 4"):
        solid_translations(K, K, m, ids)
    with pytest.raises(ValidationError, match="not in the bulk data: \\[2\\]"):
        solid_translations(K, K, m, np.array([1]))
