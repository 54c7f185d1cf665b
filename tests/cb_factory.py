"""A Craig-Bampton component of the MYSTRAN-solved thrust structure, for the tests.

The deck (tests/data/thrust_structure.dat) with the top ring tied by an RBE2 to a centre grid
1400 (z = 1 m) instead of its SPC1: holding grid 1400's six components holds every ring grid's six,
the deck's own clamp.  MYSTRAN solves it (grid 1400 held) for KGG/MGG and its clamped eigenvalues;
the component is reduced here from the matrix route's condensed model (:func:`reduce_gset`, free),
b-set grids 1400 (clamp), 900 (gimbal), 800 and 801 (attachments), ``n_q`` fixed-interface modes on
SPOINTs 9001..., written as MAA/KAA in the b-set grids' CD frames with a grid,component CSV."""
from pathlib import Path

import numpy as np
import scipy.linalg as sla

from .mystran_bench import run_deck
from .toml_text import dumps

DATA = Path(__file__).resolve().parent / "data"
BSET = (1400, 900, 800, 801)
RING = [1300 + i for i in range(12)]
TIE = ("GRID,1400,0,0.,0.,1.\nRBE2,90100,1400,123456," + ",".join(map(str, RING[:5])) + "\n,"
       + ",".join(map(str, RING[5:])) + "\n")


def tied_deck(mystran, d: Path) -> dict:
    """The deck with the ring tied to grid 1400, solved clamped at 1400: paths and eigenvalues."""
    from fem_models.io import op4
    text = (DATA / "thrust_structure.dat").read_text()
    lines = [ln for ln in text.splitlines() if not ln.startswith("SPC1") and not ln.startswith(",1306")]
    tied = "\n".join(lines).replace("ENDDATA", TIE + "SPC1,1,123456,1400\nENDDATA") + "\n"
    (d / "tied.dat").write_text(tied)
    deck = run_deck(mystran, d / "tied.dat", d / "run")
    kgg = deck.with_suffix(".OU1").rename(d / "tied_kgg_mgg.op4")
    lama = op4.read(deck.with_suffix(".OU2"))["eigen_va"].toarray().ravel()
    free = "\n".join(ln for ln in tied.splitlines() if not ln.startswith("SPC1") and ln.strip() != "SPC = 1") + "\n"
    (d / "tied_free.dat").write_text(free)
    return {"deck": deck, "op4": kgg, "free": d / "tied_free.dat", "lama": lama}


def full_interface(tied: dict, d: Path) -> Path:
    """The interface of the tied deck as a g-set model (the matrix route), clamped at grid 1400
    (its bulk data without the SPC1: the clamp holds the grid)."""
    p = d / "full_interface.toml"
    p.write_text(dumps({"format": "nastran", "units": "SI", "model": {"bulk": str(tied["free"]),
                                                                     "matrices": str(tied["op4"])},
                        "clamp": {"grid": 1400}, "gimbal": [{"engine": "E1", "grid": 900}],
                        "attach": [{"actuator": "E1-pitch", "grid": 800}, {"actuator": "E1-yaw", "grid": 801}]}))
    return p


def condensed(tied: dict, d: Path):
    """The free condensed model (``K``, ``M``, ``lab``) of the tied deck with 1400/900/800/801 kept whole."""
    from fem_models.io.gset_mesh import reduce_gset
    from fem_models.io.interface import interface_from_dict
    doc = {"format": "nastran", "units": "SI", "boundary": "free",
           "model": {"bulk": str(tied["free"]), "matrices": str(tied["op4"])},
           "vehicle_interface": {"grid": 1400}, "gimbal": [{"engine": "E1", "grid": 900}],
           "attach": [{"actuator": "E1-pitch", "grid": 800}, {"actuator": "E1-yaw", "grid": 801}]}
    r = reduce_gset(interface_from_dict(doc, base=d))
    return r.K.toarray(), r.M.toarray(), r.lab


def write_component(tied: dict, red, n_q: int, d: Path, name: str = "cb") -> Path:
    """Reduce ``red`` (:func:`condensed`) to ``n_q`` fixed-interface modes, write MAA/KAA, the
    DoF list and the bulk data (the tied deck + the SPOINTs) and an interface TOML; returns it."""
    from fem_models.io import op4
    from fem_models.io.gset import read_gset_bulk
    K, M, lab = red
    b = np.array([k for g in BSET for c in range(1, 7) for k in np.flatnonzero((lab[:, 0] == g) & (lab[:, 1] == c))])
    i = np.setdiff1d(np.arange(lab.shape[0]), b)
    _, Phi = sla.eigh(K[np.ix_(i, i)], M[np.ix_(i, i)], subset_by_index=[0, n_q - 1])
    Psi = -np.linalg.solve(K[np.ix_(i, i)], K[np.ix_(i, b)])
    T = np.zeros((lab.shape[0], b.size + n_q))
    T[b, :b.size] = np.eye(b.size)
    T[np.ix_(i, np.arange(b.size))] = Psi
    T[np.ix_(i, b.size + np.arange(n_q))] = Phi
    Mcb, Kcb = T.T @ M @ T, T.T @ K @ T
    bulk = read_gset_bulk(tied["free"])
    pos = {int(g): k for k, g in enumerate(bulk.ids)}
    Tl = np.eye(b.size + n_q)                               # basic -> each b grid's CD frame
    for k, g in enumerate(BSET):
        for a in (0, 3):
            Tl[6 * k + a:6 * k + a + 3, 6 * k + a:6 * k + a + 3] = bulk.T[pos[g]].T
    op4.write_bigmat(d / f"{name}.op4", {"MAA": Tl @ Mcb @ Tl.T, "KAA": Tl @ Kcb @ Tl.T})
    spoints = [9001 + k for k in range(n_q)]
    rows = [f"{g},{c}" for g in BSET for c in range(1, 7)] + [f"{s},0" for s in spoints]
    (d / f"{name}_dofs.csv").write_text("grid,component\n" + "\n".join(rows) + "\n")
    (d / f"{name}.dat").write_text(tied["free"].read_text().replace(
        "ENDDATA", f"SPOINT,{spoints[0]},THRU,{spoints[-1]}\nENDDATA"))
    p = d / f"{name}_interface.toml"
    p.write_text(dumps({"format": "nastran", "units": "SI",
                        "model": {"bulk": f"{name}.dat", "matrices": f"{name}.op4", "dofmap": f"{name}_dofs.csv",
                                  "component": "craig-bampton"},
                        "clamp": {"grid": 1400}, "gimbal": [{"engine": "E1", "grid": 900}],
                        "attach": [{"actuator": "E1-pitch", "grid": 800}, {"actuator": "E1-yaw", "grid": 801}]}))
    return p


def case_file(interface: Path, path: Path) -> Path:
    """The single-engine case with its structure ``interface`` and its gimbal and actuator points
    those of tests/data/thrust_structure_hardware.toml (the points of grids 900, 800 and 801)."""
    from fem_models.hardware import load_hardware

    from .toml_text import embedded_case_doc
    hw = load_hardware(DATA / "thrust_structure_hardware.toml")
    doc = embedded_case_doc("single-engine")
    doc["quick"].pop("maxh", None)
    doc.get("analysis", {}).pop("maxh", None)
    doc["quick"]["cb_modes"] = 24      # Exudyn's fixed-interface modes within a 30-mode component
    doc["name"] = "thrust-structure-cb"
    h = doc["hardware"]
    h["structure"] = {"file": str(interface), "patch_model": "rigid"}
    h["engines"][0]["gimbal"] = [float(x) for x in hw.engines[0].gimbal]
    for a, b in zip(h["actuators"], hw.actuators):
        a["structure_point"] = [float(x) for x in b.structure_point]
        a["engine_point"] = [float(x) for x in b.engine_point]
    path.write_text(dumps(doc), encoding="utf-8")
    return path
