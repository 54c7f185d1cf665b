"""Craig-Bampton components: a reduction of the MYSTRAN-solved thrust structure (free, b-set the
gimbal grid 900 and the actuator attach grids 800 and 801, 10 fixed-interface modes on SPOINTs),
written as MAA/KAA in the b-set grids' CD frames with a grid,component DoF list, read and checked
(fem_models.io.craig_bampton) against pyyeti's cb.cbcheck and the deck's mass by hand."""
import io
import math
from pathlib import Path

import numpy as np
import pytest
import scipy.linalg as sla

from fem_models.io.craig_bampton import check_craig_bampton, from_rows
from fem_models.io.dofmap import read_dof_map
from fem_models.io.gset import read_gset_bulk
from fem_models.io.interface import interface_from_dict
from masv.validation import ValidationError

from .mystran_bench import mystran, run_deck  # noqa: F401  (fixture)

DATA = Path(__file__).resolve().parent / "data"
BSET = (800, 801, 900)
NQ = 10


@pytest.fixture(scope="module")
def component(mystran, tmp_path_factory):
    """The reduction, computed here from MYSTRAN's KGG/MGG through the matrix route (free: the
    bulk data without its SPC1)."""
    from fem_models.io import op4
    from fem_models.io.gset_mesh import reduce_gset
    d = tmp_path_factory.mktemp("cb")
    deck = run_deck(mystran, DATA / "thrust_structure.dat", d / "run")
    kgg = deck.with_suffix(".OU1").rename(d / "kgg_mgg.op4")
    text = deck.read_text()
    free = "\n".join(ln for ln in text.splitlines() if not ln.startswith("SPC1") and ln.strip() != "SPC = 1")
    spoints = [9001 + k for k in range(NQ)]
    (d / "free.dat").write_text(free)
    (d / "cb.dat").write_text(free.replace("ENDDATA", f"SPOINT,{spoints[0]},THRU,{spoints[-1]}\nENDDATA"))
    doc = {"format": "nastran", "units": "SI", "boundary": "free",
           "model": {"bulk": str(d / "free.dat"), "matrices": str(kgg)},
           "vehicle_interface": {"grids": [1300 + i for i in range(12)]},
           "gimbal": [{"engine": "E1", "grid": 900}],
           "attach": [{"actuator": "E1-pitch", "grid": 800}, {"actuator": "E1-yaw", "grid": 801}]}
    r = reduce_gset(interface_from_dict(doc, base=d))
    K, M, lab = r.K.toarray(), r.M.toarray(), r.lab
    b = np.array([k for g in BSET for c in range(1, 7) for k in np.flatnonzero((lab[:, 0] == g) & (lab[:, 1] == c))])
    i = np.setdiff1d(np.arange(lab.shape[0]), b)
    w2, Phi = sla.eigh(K[np.ix_(i, i)], M[np.ix_(i, i)], subset_by_index=[0, NQ - 1])
    Psi = -np.linalg.solve(K[np.ix_(i, i)], K[np.ix_(i, b)])
    T = np.zeros((lab.shape[0], b.size + NQ))
    T[b, :b.size] = np.eye(b.size)
    T[np.ix_(i, np.arange(b.size))] = Psi
    T[np.ix_(i, b.size + np.arange(NQ))] = Phi
    Mcb, Kcb = T.T @ M @ T, T.T @ K @ T
    bulk = read_gset_bulk(d / "free.dat")
    pos = {int(g): k for k, g in enumerate(bulk.ids)}
    Tl = np.eye(b.size + NQ)                               # basic -> each b grid's CD frame
    for k, g in enumerate(BSET):
        for a in (0, 3):
            Tl[6 * k + a:6 * k + a + 3, 6 * k + a:6 * k + a + 3] = bulk.T[pos[g]].T
    Mcd, Kcd = Tl @ Mcb @ Tl.T, Tl @ Kcb @ Tl.T
    op4.write_bigmat(d / "cb.op4", {"MAA": Mcd, "KAA": Kcd})
    rows = [f"{g},{c}" for g in BSET for c in range(1, 7)] + [f"{s},0" for s in spoints]
    (d / "cb_dofs.csv").write_text("grid,component\n" + "\n".join(rows) + "\n")
    return {"dir": d, "bulk": d / "cb.dat", "op4": d / "cb.op4", "csv": d / "cb_dofs.csv", "w2": w2,
            "basic": (Mcb, Kcb)}


def _read(c, op4_path=None):
    from fem_models.io.nastran import read_matrices
    M, K = read_matrices(op4_path or c["op4"], "MAA", "KAA")
    dm = read_dof_map(c["csv"])
    return from_rows(M, K, dm.grid, dm.comp, read_gset_bulk(c["bulk"]))


def test_component_checks_and_mass(component):
    cb = _read(component)
    out = check_craig_bampton(cb)
    perimeter = 12 * 2 * 1.2 * math.sin(math.pi / 12)
    m = 2700.0 * (perimeter * 1.0 * 4e-3 + perimeter * 2e-3 + 4 * math.hypot(1.08, 0.6) * 3e-3) + 35.0
    assert out["mass"] == pytest.approx(m, rel=1e-10)
    assert out["rigid_residual"] < 1e-10
    assert out["q_frequencies_hz"] == pytest.approx(np.sqrt(component["w2"]) / (2 * np.pi), rel=1e-9)


def test_component_agrees_with_pyyeti_cbcheck(component):
    """pyyeti's geometry rigid-body modes and fixed-base frequencies of the same matrices."""
    from fem_models.io._pyyeti import nastran
    nastran()
    from pyyeti import cb as pcb
    from pyyeti.nastran import n2p
    c = _read(component)
    uset = None
    for g, x in zip(c.bgrids, c.xyz):
        uset = n2p.addgrid(uset, int(g), "b", 0, list(x), 0)
    out = pcb.cbcheck(io.StringIO(), c.M, c.K, np.arange(c.nb), np.arange(12, 18), uset, uref=[0.0, 0.0, 0.0])
    ours = check_craig_bampton(c)
    rbg = out.rbg
    Mr = rbg.T @ c.M[:c.nb, :c.nb] @ rbg
    assert np.abs(Mr - ours["rigid_mass"]).max() < 1e-9 * np.abs(Mr).max()
    assert np.sort(out.cb_frq) == pytest.approx(ours["q_frequencies_hz"], rel=1e-9)


def test_bad_components_are_refused(component, tmp_path):
    from fem_models.io import op4
    Mcb, Kcb = component["basic"]
    d = component["dir"]
    # written in basic although grids 800/801/900 are displaced in CD 2 and 3: rigid check fails
    op4.write_bigmat(tmp_path / "basic.op4", {"MAA": Mcb, "KAA": Kcb})
    with pytest.raises(ValidationError, match=r"KAA: the b-set stiffness resists a rigid-body motion.*grid 80[01]"):
        check_craig_bampton(_read(component, tmp_path / "basic.op4"))
    # modes not mass-normalised
    M2 = op4.read(d / "cb.op4")["maa"].toarray()
    M2[18:, 18:] *= 2.0
    op4.write_bigmat(tmp_path / "mass.op4", {"MAA": M2, "KAA": op4.read(d / "cb.op4")["kaa"]})
    with pytest.raises(ValidationError, match=r"model.MAA: MAA: the q-set mass is not the identity"):
        check_craig_bampton(_read(component, tmp_path / "mass.op4"))
