"""The matrix route on a real Nastran-compatible solver's output: a beam/shell thrust structure
(tests/data/thrust_structure.dat, written by benchmarks/thrust_deck.py: CQUAD4 skirt in a
cylindrical CORD2C with CD = cylindrical, CBAR ring and cone, CELAS2 bushings, RBE2 spiders,
CONM2 on a grid displaced in a nested CORD2R) solved by MYSTRAN in the test.

The references are MYSTRAN's own results: its Lanczos eigenvalues (LAMA) of the clamped model with
the RBE2s it applies itself, and its SOL 101 displacements printed in the F06 (7 digits), against
the imported 3-DoF mesh with the interface patches rigid (an RBE2 on each single-grid triad, the
project's patch model) and the clamp held.  The total mass is checked against the deck's
dimensions by hand.
"""
import math
from pathlib import Path

import numpy as np
import pytest
import scipy.linalg as sla

from fem_models.io.assemble import import_model
from fem_models.io.interface import interface_from_dict
from fem_models.patches import rigid_slave_blocks
from masv.validation import ValidationError

from .mystran_bench import f06_displacements, mystran, run_deck  # noqa: F401  (fixture)
from .toml_text import dumps

DATA = Path(__file__).resolve().parent / "data"
CLAMP = [1300 + i for i in range(12)]


def interface(tmp, bulk, matrices, **over):
    doc = {"format": "nastran", "units": "SI", "model": {"bulk": str(bulk), "matrices": str(matrices)},
           "clamp": {"grids": CLAMP}, "gimbal": [{"engine": "E1", "grid": 900}],
           "attach": [{"actuator": "E1-pitch", "grid": 800}, {"actuator": "E1-yaw", "grid": 801}]}
    for k, v in over.items():
        if v is None:
            doc.pop(k)
        else:
            doc[k] = v
    return interface_from_dict(doc, base=tmp, source="test")


@pytest.fixture(scope="module")
def solved(mystran, tmp_path_factory):
    d = tmp_path_factory.mktemp("mystran")
    deck = run_deck(mystran, DATA / "thrust_structure.dat", d / "modes")
    static = run_deck(mystran, DATA / "thrust_structure_static.dat", d / "static")
    op4 = deck.with_suffix(".OU1").rename(deck.parent / "kgg_mgg.op4")
    lam = deck.with_suffix(".OU2").rename(deck.parent / "lama.op4")
    return {"dir": d, "deck": deck, "op4": op4, "lama": lam, "static": static}


def rigid_patch_system(mesh):
    """S (3n x nq): clamp held, every interface patch a rigid body on its centroid (6 masters)."""
    fixed = np.zeros(mesh.n_nodes, bool)
    fixed[mesh.node_sets["clamp"].nodes] = True
    patches = [ns for name, ns in mesh.node_sets.items() if name != "clamp"]
    for ns in patches:
        fixed[ns.nodes] = True
    free = np.flatnonzero(~fixed)
    fd = (3 * free[:, None] + np.arange(3)).ravel()
    S = np.zeros((mesh.n_dofs, fd.size + 6 * len(patches)))
    S[fd, np.arange(fd.size)] = 1.0
    for k, ns in enumerate(patches):
        for i, blk in zip(ns.nodes, rigid_slave_blocks(ns, mesh.nodes)):
            S[3 * i:3 * i + 3, fd.size + 6 * k:fd.size + 6 * k + 6] = blk
    return S, fd.size, patches


def test_modes_equal_mystrans_lanczos(solved, tmp_path):
    from fem_models.io import op4
    mesh = import_model(interface(tmp_path, solved["deck"], solved["op4"]))
    S, _, _ = rigid_patch_system(mesh)
    K, M = S.T @ mesh.K.toarray() @ S, S.T @ mesh.M.toarray() @ S
    lam = sla.eigh(K, M, eigvals_only=True)
    ref = op4.read(solved["lama"])["eigen_va"].toarray().ravel()      # MYSTRAN names LAMA EIGEN_VAL
    assert ref.size == 12 and ref.min() > 0
    assert np.abs(lam[:12] / ref - 1).max() < 1e-6
    assert "order input" in mesh.provenance["gset"]                    # MYSTRAN: the GRID cards' order


def test_mass_is_the_decks_by_hand(solved, tmp_path):
    """Skirt: 12 flat panels of a 1.2 m radius, 1 m, 4 mm, 2700 kg/m^3; ring: the same perimeter,
    A = 2e-3 m^2; cone: 4 struts from (1.2, 0, 0) to (0.12, 0, -0.6), A = 3e-3; block CONM2 35 kg."""
    mesh = import_model(interface(tmp_path, solved["deck"], solved["op4"]))
    perimeter = 12 * 2 * 1.2 * math.sin(math.pi / 12)
    strut = math.hypot(1.2 - 0.12, 0.6)
    m = 2700.0 * (perimeter * 1.0 * 4e-3 + perimeter * 2e-3 + 4 * strut * 3e-3) + 35.0
    assert mesh.total_mass() == pytest.approx(m, rel=1e-12)


def test_static_deflections_equal_mystrans(solved, tmp_path):
    """SOL 101: FORCE/MOMENT on the gimbal grid 900 (CD = nested CORD2R 3) and the attach grid 800
    (CD = CORD2R 2), in basic.  The gimbal grid's 6 displacements and the skirt grids'
    translations (CD = cylindrical) against the F06, turned to basic with the deck's frames."""
    from fem_models.io.gset import read_gset_bulk
    mesh = import_model(interface(tmp_path, solved["deck"], solved["op4"]))
    S, nf, patches = rigid_patch_system(mesh)
    K = S.T @ mesh.K.toarray() @ S
    F = np.zeros(K.shape[0])
    names = [ns.name for ns in patches]
    F[nf + 6 * names.index("gimbal:E1") + np.arange(6)] = [1000.0, -2000.0, 5000.0, 300.0, -100.0, 50.0]
    F[nf + 6 * names.index("attach:E1-pitch") + np.arange(3)] = [-500.0, 800.0, 0.0]
    q = np.linalg.solve(K, F)
    ref = f06_displacements(solved["static"].with_suffix(".F06"))
    model = read_gset_bulk(solved["deck"])
    pos = {int(g): k for k, g in enumerate(model.ids)}

    def basic(g):
        T = model.T[pos[g]]
        r = np.asarray(ref[g])
        return np.concatenate([T @ r[:3], T @ r[3:]])
    g900 = q[nf + 6 * names.index("gimbal:E1") + np.arange(6)]
    scale = np.abs(basic(900)).max()
    assert np.abs(g900 - basic(900)).max() < 2e-6 * scale
    u = (S @ q).reshape(-1, 3)
    xyz = mesh.nodes
    checked = 0
    for g in (1000, 1003, 1105, 1207):
        i = int(np.argmin(np.linalg.norm(xyz - model.xyz[pos[g]], axis=1)))
        assert np.abs(u[i] - basic(g)[:3]).max() < 2e-6 * scale
        checked += 1
    assert checked == 4


def test_rotational_mass_off_an_interface_is_refused(solved, tmp_path):
    """The block CONM2's inertia sits on grid 900: named as a patch of other grids (not a single
    grid), 900's rotations would be condensed: refused, naming the grid."""
    bad = interface(tmp_path, solved["deck"], solved["op4"],
                    gimbal=[{"engine": "E1", "grids": [20001, 20004, 20007, 20010]}])
    with pytest.raises(ValidationError, match=r"grid 900 component [456] carries mass"):
        import_model(bad)


def test_matrices_of_another_model_are_refused(solved, tmp_path):
    text = solved["deck"].read_text().replace("GRID,1000,1,1.2,0.,0.,1", "GRID,1000,1,1.25,0.,0.,1")
    other = tmp_path / "moved.dat"
    other.write_text(text)
    with pytest.raises(ValidationError, match=r"resists a rigid-body motion in every g-set order tried"):
        import_model(interface(tmp_path, other, solved["op4"]))


def test_refusals_name_card_grid_and_support(solved, tmp_path):
    text = solved["deck"].read_text()
    p = tmp_path / "rbe3.dat"
    p.write_text(text.replace("ENDDATA", "RBE3,99999,,900,123456,1.0,123,1000,1001\nENDDATA"))
    with pytest.raises(ValidationError, match=r"RBE3.*not supported; supported rigid elements.*RBE2"):
        import_model(interface(tmp_path, p, solved["op4"]))
    with pytest.raises(ValidationError, match=r"no matrix 'KAAx' in .*it holds \['KGG', 'MGG'\]"):
        import_model(interface(tmp_path, solved["deck"], solved["op4"],
                               model={"bulk": str(solved["deck"]), "matrices": str(solved["op4"]), "stiffness": "KAAx"}))
    with pytest.raises(ValidationError, match=r"overlapping patches: grid 1300"):
        import_model(interface(tmp_path, solved["deck"], solved["op4"],
                               attach=[{"actuator": "E1-pitch", "grids": [1300, 1001, 1002]},
                                       {"actuator": "E1-yaw", "grid": 801}]))
    dmig = tmp_path / "k.op4"                          # DMIG text under an .op4 name: said so
    dmig.write_text("DMIG    KGG            0       6       2       0                       6\n")
    with pytest.raises(ValidationError, match=r"not a readable OP4 file .*DMIG matrices are read from a bulk-data file"):
        import_model(interface(tmp_path, solved["deck"], dmig))
    with pytest.raises(ValidationError, match=r"grid 20002 is a dependent grid of an RBE2"):
        import_model(interface(tmp_path, solved["deck"], solved["op4"], gimbal=[{"engine": "E1", "grid": 20002}]))


def test_indefinite_conm2_inertia_is_refused(mystran, tmp_path):
    """A CONM2 inertia that is not positive definite (I11 I22 - I21^2 < 0) on the gimbal grid:
    MYSTRAN's Lanczos then returns negative eigenvalues; the import refuses it, naming grid 900."""
    text = (DATA / "thrust_structure.dat").read_text()
    bad = text.replace(",1.2,0.1,0.9,0.05,0.02,0.7", ",1.2,0.9,0.7,0.05,0.,0.02")
    assert bad != text
    (tmp_path / "bad.dat").write_text(bad)
    deck = run_deck(mystran, tmp_path / "bad.dat", tmp_path / "run")
    op4 = deck.with_suffix(".OU1").rename(deck.parent / "bad.op4")
    with pytest.raises(ValidationError, match=r"model.mass: the mass on the kept DoF has 1 zero or negative "
                                              r"eigenvalues .*grid 900 component [456]"):
        import_model(interface(tmp_path, deck, op4))


def test_dmig_matrices_give_the_same_modes(solved, tmp_path):
    """MYSTRAN's KGG/MGG written as DMIG cards (labelled by grid and component, so no order to
    guess) in a bulk file: the same eigenvalues as through the OP4, to the cards' precision
    (pyyeti writes large-field reals with 9-10 significant digits: measured 2.7e-8 here)."""
    import pandas as pd

    from fem_models.io import op4
    from fem_models.io._pyyeti import nastran
    bulk, _, _ = nastran()
    grids = [int(ln.split(",")[1]) for ln in solved["deck"].read_text().splitlines() if ln.startswith("GRID,")]
    idx = pd.MultiIndex.from_tuples([(g, c) for g in grids for c in range(1, 7)], names=["id", "dof"])
    mats = op4.read(solved["op4"])
    dct = {name.upper(): pd.DataFrame(mats[name].toarray(), index=idx, columns=idx) for name in ("kgg", "mgg")}
    p = tmp_path / "matrices.pch"
    bulk.wtdmig(str(p), dct)
    a = import_model(interface(tmp_path, solved["deck"], solved["op4"]))
    b = import_model(interface(tmp_path, solved["deck"], p))
    assert "order ascending" in b.provenance["gset"]
    la = [sla.eigh(*(S.T @ A.toarray() @ S for A in (m.K, m.M)), eigvals_only=True)[:12]
          for m, (S, _, _) in ((m, rigid_patch_system(m)) for m in (a, b))]
    assert np.abs(la[0] / la[1] - 1).max() < 1e-7
    with pytest.raises(ValidationError, match=r"model.stiffness: no DMIG 'KAA' in matrices.pch; it holds \['KGG', 'MGG'\]"):
        import_model(interface(tmp_path, solved["deck"], p,
                               model={"bulk": str(solved["deck"]), "matrices": str(p), "stiffness": "KAA"}))


def test_cli_import_says_what_it_did(solved, tmp_path, capsys):
    from fem_models.mesh import load_mesh
    from verification.cli import main
    doc = {"format": "nastran", "units": "SI", "model": {"bulk": str(solved["deck"]), "matrices": str(solved["op4"])},
           "clamp": {"grids": CLAMP}, "gimbal": [{"engine": "E1", "grid": 900}],
           "attach": [{"actuator": "E1-pitch", "grid": 800}, {"actuator": "E1-yaw", "grid": 801}]}
    (tmp_path / "i.toml").write_text(dumps(doc), encoding="utf-8")
    assert main(["import", "nastran", "--interface", str(tmp_path / "i.toml"), "-o", str(tmp_path / "m.npz")]) == 0
    out = capsys.readouterr().out
    assert "condensed: 114 massless DoF condensed exactly" in out and "gimbal:E1: grid 900" in out
    assert load_mesh(tmp_path / "m.npz").node_sets["gimbal:E1"].nodes.size == 3


def test_system_with_the_engine_equals_mystran_with_a_conm2(mystran, tmp_path):
    """The imported structure in the project's FE system (the hardware's rigid RS-25-like engine on
    the gimbal grid's triad, the actuator patches rigid), gimbals locked, against MYSTRAN with the
    same engine as a CONM2 on a grid at its centre of mass, tied to grid 900 by an RBE2: the same
    eigenvalues to 1e-6.  (The engine's inertia about its centre is diagonal in basic; MYSTRAN's
    CONM2 with an offset and products of inertia in a rotated CID gave 6 negative eigenvalues and
    a 6 x 6 mass that differs from the parallel-axis transformation by 32 %: not used.)"""
    from fem_models.hardware import engine_mass_properties, load_hardware
    from fem_models.io import op4
    from fem_models.system import assemble_system
    hw = load_hardware(DATA / "thrust_structure_hardware.toml")
    mp = engine_mass_properties(hw.engines[0])
    J = mp.inertia_about(mp.cg)
    assert np.abs(J - np.diag(np.diag(J))).max() < 1e-9 * J.max()
    c = hw.engines[0].gimbal + mp.cg
    f = "{:.9E}".format                                           # 16-character fields
    engine = (f"GRID,950,0,{f(c[0])},{f(c[1])},{f(c[2])}\nRBE2,98,900,123456,950\n"
              f"CONM2,99,950,0,{f(mp.mass)},0.,0.,0.,\n,{f(J[0, 0])},0.,{f(J[1, 1])},0.,0.,{f(J[2, 2])}\n")
    (tmp_path / "engine.dat").write_text((DATA / "thrust_structure.dat").read_text().replace("ENDDATA", engine + "ENDDATA"))
    deck = run_deck(mystran, tmp_path / "engine.dat", tmp_path / "run")
    ref = op4.read(deck.with_suffix(".OU2"))["eigen_va"].toarray().ravel()
    mesh = import_model(interface(tmp_path, DATA / "thrust_structure.dat", _op4_of(mystran, tmp_path)), hardware=hw)
    system = assemble_system(mesh, hw)
    keep = np.setdiff1d(np.arange(system.n_dofs), system.beta_index)
    K, M = (A[keep][:, keep].toarray() for A in (system.K, system.M))
    lam = sla.eigh(K, M, eigvals_only=True)
    assert ref.size == 12 and ref.min() > 0
    assert np.abs(lam[:12] / ref - 1).max() < 1e-6


def _op4_of(mystran, tmp_path):
    deck = run_deck(mystran, DATA / "thrust_structure.dat", tmp_path / "plain")
    return deck.with_suffix(".OU1").rename(deck.parent / "kgg_mgg.op4")


def test_scalar_point_between_springs(mystran, tmp_path):
    """An SPOINT joining two CELAS2 springs between the coincident cone-end and bushing grids
    20001/20002 (component 3): MYSTRAN puts it in the g-set where its card is (after the grids
    here), the importer finds that order by the rigid-body check (the scalar point follows the
    grids statically), condenses it (massless) and gives MYSTRAN's eigenvalues.  (MYSTRAN takes
    component 1 for a scalar point on CELAS2, where Nastran takes 0 or blank.)"""
    from fem_models.io import op4
    springs = "SPOINT,7001\nCELAS2,95001,2.0e8,20001,3,7001,1\nCELAS2,95002,3.0e8,7001,1,20002,3\n"
    (tmp_path / "sp.dat").write_text((DATA / "thrust_structure.dat").read_text().replace("ENDDATA", springs + "ENDDATA"))
    deck = run_deck(mystran, tmp_path / "sp.dat", tmp_path / "run")
    mats = deck.with_suffix(".OU1").rename(deck.parent / "sp.op4")
    mesh = import_model(interface(tmp_path, deck, mats))
    assert "1 scalar points), order input" in mesh.provenance["gset"]
    S, _, _ = rigid_patch_system(mesh)
    lam = sla.eigh(S.T @ mesh.K.toarray() @ S, S.T @ mesh.M.toarray() @ S, eigvals_only=True)[:12]
    ref = op4.read(deck.with_suffix(".OU2"))["eigen_va"].toarray().ravel()
    assert np.abs(lam / ref - 1).max() < 1e-6
    plain = op4.read(solved_lama(mystran, tmp_path))["eigen_va"].toarray().ravel()
    assert abs(ref[0] / plain[0] - 1) > 1e-7                        # the springs are in the modes


def solved_lama(mystran, tmp_path):
    deck = run_deck(mystran, DATA / "thrust_structure.dat", tmp_path / "plain_lama")
    return deck.with_suffix(".OU2")


def _deck_case(tmp_path, mystran):
    """The single-engine case with its structure the MYSTRAN-solved deck (interface TOML) and its
    gimbal and actuator points those of tests/data/thrust_structure_hardware.toml."""
    from fem_models.hardware import load_hardware

    from .toml_text import embedded_case_doc
    iface = tmp_path / "interface.toml"
    op4 = _op4_of(mystran, tmp_path)
    deck = op4.parent / "thrust_structure.dat"
    iface.write_text(dumps({"format": "nastran", "units": "SI", "model": {"bulk": str(deck), "matrices": str(op4)},
                            "clamp": {"grids": CLAMP}, "gimbal": [{"engine": "E1", "grid": 900}],
                            "attach": [{"actuator": "E1-pitch", "grid": 800}, {"actuator": "E1-yaw", "grid": 801}]}))
    hw = load_hardware(DATA / "thrust_structure_hardware.toml")
    doc = embedded_case_doc("single-engine")
    doc["quick"].pop("maxh", None)
    doc.get("analysis", {}).pop("maxh", None)
    doc["name"] = "thrust-structure-deck"
    h = doc["hardware"]
    h["structure"] = {"file": str(iface), "patch_model": "rigid"}
    h["engines"][0]["gimbal"] = [float(x) for x in hw.engines[0].gimbal]
    for a, b in zip(h["actuators"], hw.actuators):
        a["structure_point"] = [float(x) for x in b.structure_point]
        a["engine_point"] = [float(x) for x in b.engine_point]
    (tmp_path / "case.toml").write_text(dumps(doc), encoding="utf-8")
    return tmp_path / "case.toml"


@pytest.mark.slow
def test_verify_config_runs_on_the_mystran_deck(mystran, tmp_path):
    """``masv verify --config`` on a case naming the deck's interface: both formulations run on the
    imported beam/shell structure (triads on the single grids) and every check passes but Exudyn's
    highest V6 spring modes at --quick's basis (below), among them the mass (V3, against the bulk
    data), the dense modal check (V4), geometry (V5), MASV against the full FEM (V6), the static
    compliance (V7) and the convergence studies (V10)."""
    import json

    from verification.cli import main
    case = _deck_case(tmp_path, mystran)
    rc = main(["verify", "--config", str(case), "--quick", "--out", str(tmp_path / "out"),
               "--json", str(tmp_path / "r.json")])
    assert rc in (0, 1)
    res = json.loads((tmp_path / "r.json").read_text())["cases"][0]
    checks = res["checks"]
    assert checks and not res.get("error")
    must = [c for c in checks if c["id"] in ("V3", "V4", "V5", "V7", "V10")
            or (c["id"] == "V6" and "MASV" in c["compared"]["formulation"])]
    assert {c["id"] for c in must} == {"V3", "V4", "V5", "V6", "V7", "V10"}
    assert all(c["passed"] for c in must), [c["quantity"] for c in must if not c["passed"]]
    # a structure the project does not generate, as compliant as its engine is heavy (3.4 t on
    # 196 kg): every check but Exudyn's two highest V6 spring modes, which --quick's 24
    # Craig-Bampton modes resolve to 1.5e-4 of the full FEM (tolerance 1e-4; 40 modes pass)
    bad = [(c["id"], c["quantity"]) for c in checks if not c["passed"]]
    assert all(i == "V6" for i, _ in bad) and len(bad) <= 2, bad
    v3 = next(c for c in checks if c["id"] == "V3" and c["quantity"] == "structure mass")
    assert "bulk data" in v3["reference"]["formulation"]


def test_under_integrated_solid_mass_is_refused(mystran, tmp_path):
    """A block of 30 ten-grid CTETRA (tests/data/tet10_block.dat) solved by MYSTRAN: its lumped
    CTETRA mass is exact in total (108 kg = 2700 kg/m^3 x 0.04 m^3) but singular (12 zero
    eigenvalues on the translations, counted here with numpy): the solid route refuses it, saying
    how many."""
    from fem_models.io import op4
    deck = run_deck(mystran, DATA / "tet10_block.dat", tmp_path / "run")
    mats = deck.with_suffix(".OU1").rename(deck.parent / "block.op4")
    M = op4.read(mats)["mgg"].toarray()
    tr = np.ones(M.shape[0], bool)
    for c in (3, 4, 5):
        tr[c::6] = False
    w = np.linalg.eigvalsh(M[np.ix_(tr, tr)])
    zero = int(np.sum(w < 1e-12 * w.max()))
    assert zero == 12 and M[np.ix_(tr, tr)].sum() / 3 == pytest.approx(108.0, rel=1e-12)
    doc = {"format": "nastran", "units": "SI", "model": {"bulk": str(deck), "matrices": str(mats)},
           "clamp": {"grids": [1, 2, 3, 4, 25, 26, 27, 28, 53]}, "gimbal": [{"engine": "E1", "grids": [5, 6, 7, 8]}],
           "attach": [{"actuator": "A", "grids": [14, 15, 22, 23]}]}
    with pytest.raises(ValidationError, match=rf"model.mass: the mass on the kept DoF has {zero} zero or negative "
                                              r"eigenvalues \(of 297"):
        import_model(interface_from_dict(doc, base=tmp_path, source="test"))


def test_free_structure_has_six_rigid_modes(solved, tmp_path):
    """The same deck without its SPC1 imported free (flight: the top ring the vehicle interface):
    with the single-grid triads rigid, K has exactly the six rigid-body zero modes of a free body,
    and the rigid-body mass is the deck's mass by hand."""
    text = solved["deck"].read_text()
    free = tmp_path / "free.dat"
    free.write_text("\n".join(ln for ln in text.splitlines() if not ln.startswith("SPC1") and ln.strip() != "SPC = 1"))
    mesh = import_model(interface(tmp_path, free, solved["op4"], boundary="free",
                                  vehicle_interface={"grids": CLAMP}, clamp=None))
    patches = [ns for name, ns in mesh.node_sets.items() if name.startswith(("gimbal", "attach"))]
    fixed = np.zeros(mesh.n_nodes, bool)
    for ns in patches:
        fixed[ns.nodes] = True
    fd = (3 * np.flatnonzero(~fixed)[:, None] + np.arange(3)).ravel()
    S = np.zeros((mesh.n_dofs, fd.size + 6 * len(patches)))
    S[fd, np.arange(fd.size)] = 1.0
    for k, ns in enumerate(patches):
        for i, blk in zip(ns.nodes, rigid_slave_blocks(ns, mesh.nodes)):
            S[3 * i:3 * i + 3, fd.size + 6 * k:fd.size + 6 * k + 6] = blk
    lam = sla.eigh(S.T @ mesh.K.toarray() @ S, S.T @ mesh.M.toarray() @ S, eigvals_only=True)
    assert np.sum(np.abs(lam) < 1e-6 * lam.max()) == 6 and lam[6] > 1e3
    perimeter = 12 * 2 * 1.2 * math.sin(math.pi / 12)
    m = 2700.0 * (perimeter * 4e-3 + perimeter * 2e-3 + 4 * math.hypot(1.08, 0.6) * 3e-3) + 35.0
    assert mesh.total_mass() == pytest.approx(m, rel=1e-12)


def test_single_grid_interfaces_refuse_the_rbe3_fitting(solved, tmp_path):
    """A single grid's 6 DoF ride on a triad of nodes that only a rigid fitting reproduces exactly:
    the RBE3 patch model is refused, naming the grids."""
    from fem_models.hardware import load_hardware
    from fem_models.system import assemble_system
    mesh = import_model(interface(tmp_path, solved["deck"], solved["op4"]))
    hw = load_hardware(DATA / "thrust_structure_hardware.toml")
    with pytest.raises(ValidationError, match=r"single-grid interfaces \(.*grid 900.*\) need the rigid patch model"):
        assemble_system(mesh, hw, patch_model="rbe3")
    assert assemble_system(mesh, hw, patch_model="rigid").n_dofs > 0
