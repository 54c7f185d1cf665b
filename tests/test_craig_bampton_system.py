"""A Craig-Bampton component in both formulations (fem_models.io.cb_mesh): the MYSTRAN-solved
thrust structure with its ring tied to grid 1400 (tests/cb_factory.py), reduced to b-set grids
1400 (clamp), 900 (gimbal), 800 and 801 (attachments) and n_q fixed-interface modes.

Physics: with every fixed-interface mode (n_q = the interior's 114 DoF) the reduction is an exact
change of coordinates, so the component gives the full deck's eigenvalues (MYSTRAN's own Lanczos
for the structure alone) and the full deck's MASV modal data to rounding; with fewer modes the
elastic frequencies converge to them from above as n_q grows (the Rayleigh-Ritz bound of a
reduction), while the gimbal modes on the exact residual are exact for any q-set."""
import dataclasses
import math
import tomllib

import numpy as np
import pytest
import scipy.linalg as sla

from fem_models.hardware import engine_mass_properties, load_hardware
from fem_models.hardware.description import StructureSpec
from fem_models.io.assemble import import_model
from fem_models.io.interface import interface_from_dict, load_interface
from fem_models.modes import compute_modal_data, rigid_frequencies_hz, vehicle_mass_matrix
from fem_models.system import assemble_system, rigid_body_motion
from masv.validation import ValidationError

from . import cb_factory as cbf
from .mystran_bench import mystran  # noqa: F401  (fixture)
from .test_import_mystran import rigid_patch_system

ALL = 114          # interior DoF of the condensed tied deck (138 rows - 24 b-set)
COUNTS = (3, 9, 30, ALL)


@pytest.fixture(scope="module")
def bench(mystran, tmp_path_factory):
    d = tmp_path_factory.mktemp("cbsys")
    tied = cbf.tied_deck(mystran, d)
    red = cbf.condensed(tied, d)
    assert red[0].shape[0] - 6 * len(cbf.BSET) == ALL
    hw = load_hardware(cbf.DATA / "thrust_structure_hardware.toml")
    full = import_model(cbf.full_interface(tied, d), hardware=hw)
    comps = {n: import_model(cbf.write_component(tied, red, n, d, f"cb{n}"), hardware=hw) for n in COUNTS}
    return {"dir": d, "tied": tied, "red": red, "hw": hw, "full": full, "cb": comps}


def _locked_eigenvalues(mesh, hw):
    s = assemble_system(mesh, hw)
    keep = np.setdiff1d(np.arange(s.n_dofs), s.beta_index)
    return sla.eigh(*(A[keep][:, keep].toarray() for A in (s.K, s.M)), eigvals_only=True)


def test_full_q_set_is_mystran_and_the_full_deck(bench):
    """All 114 modes: the structure alone (patches rigid, clamp held) has MYSTRAN's 12 Lanczos
    eigenvalues, and with the engine the full deck's system eigenvalues; the mass is the deck's."""
    mesh = bench["cb"][ALL]
    S, _, _ = rigid_patch_system(mesh)
    lam = sla.eigh(S.T @ mesh.K.toarray() @ S, S.T @ mesh.M.toarray() @ S, eigvals_only=True)[:12]
    ref = bench["tied"]["lama"]
    assert ref.size == 12 and np.abs(lam / ref - 1).max() < 1e-6
    a, b = (_locked_eigenvalues(m, bench["hw"])[:30] for m in (mesh, bench["full"]))
    assert np.abs(a / b - 1).max() < 1e-8
    perimeter = 12 * 2 * 1.2 * math.sin(math.pi / 12)
    m = 2700.0 * (perimeter * 4e-3 + perimeter * 2e-3 + 4 * math.hypot(1.08, 0.6) * 3e-3) + 35.0
    assert mesh.total_mass() == pytest.approx(m, rel=1e-12)
    assert float(mesh.provenance["bulk_mass_kg"]) == pytest.approx(m, rel=1e-12)


def _masv(mesh, hw):
    md = compute_modal_data(mesh, hw, n_modes=14)
    K_ac = np.array([a.params.K_ac for a in hw.actuators])
    fp, fl = rigid_frequencies_hz(md, K_ac)
    return np.concatenate([fp, fl]), md.omega[md.n_rigid:md.n_rigid + 6] / (2 * np.pi)


def test_masv_modal_data_converge_with_the_q_set(bench):
    """MASV's pendulum and load-resonance frequencies (the gimbal modes with the actuators as
    springs and rigid, on the exact residual) are the full deck's for ANY q-set: the residual seen
    at the actuator and gimbal ports is the b-set's static flexibility, which the constraint modes
    keep exactly.  The elastic modes (with the engine) converge from above as n_q grows and are
    the deck's to rounding with every mode (measured max relative error of the first six:
    7.5e-3, 6.5e-4, 1.8e-4, 1.5e-12 for n_q = 3, 9, 30, 114)."""
    hw = bench["hw"]
    gimbal_ref, elastic_ref = _masv(bench["full"], hw)
    err = []
    for n in COUNTS:
        gimbal, elastic = _masv(bench["cb"][n], hw)
        assert np.abs(gimbal / gimbal_ref - 1).max() < 1e-10
        assert np.all(elastic >= elastic_ref * (1 - 1e-10))          # a reduction only stiffens
        err.append(np.abs(elastic / elastic_ref - 1).max())
    assert err[0] > err[1] > err[2] > 1e6 * err[3]
    assert 1e-3 < err[0] < 1e-2 and err[2] < 3e-4 and err[3] < 1e-9


def test_q_set_in_threes_and_bad_components(bench, tmp_path):
    """A q-set of 10 uses its 9 lowest modes (said); refusals name the field and the grid."""
    from .toml_text import dumps
    tied, red, d = bench["tied"], bench["red"], bench["dir"]
    p = cbf.write_component(tied, red, 10, d, "cb10")
    mesh = import_model(p, hardware=bench["hw"])
    assert "9 of 10 modes used" in mesh.provenance["q_set"] and "highest 1 dropped" in mesh.provenance["q_set"]
    a, b = (_locked_eigenvalues(m, bench["hw"])[:8] for m in (mesh, bench["cb"][9]))
    assert np.abs(a / b - 1).max() < 1e-10
    model = {"bulk": str(d / "cb9.dat"), "matrices": str(d / "cb9.op4"), "dofmap": str(d / "cb9_dofs.csv"),
             "component": "craig-bampton"}
    doc = {"format": "nastran", "units": "SI", "model": model,
           "clamp": {"grid": 1400}, "gimbal": [{"engine": "E1", "grid": 900}],
           "attach": [{"actuator": "E1-pitch", "grid": 800}]}
    (tmp_path / "loose.toml").write_text(dumps(doc))
    with pytest.raises(ValidationError, match=r"b-set grid 801 is in no patch"):
        import_model(load_interface(tmp_path / "loose.toml"))
    doc["attach"] = [{"actuator": "E1-pitch", "grid": 800}, {"actuator": "E1-yaw", "grid": 1300}]
    (tmp_path / "off.toml").write_text(dumps(doc))
    with pytest.raises(ValidationError, match=r"grid 1300 is not in the component's b-set \(b-set grids: \[1400, 900"):
        import_model(load_interface(tmp_path / "off.toml"))
    doc["attach"][1]["grid"] = 801
    doc["model"].pop("dofmap")
    (tmp_path / "nomap.toml").write_text(dumps(doc))
    with pytest.raises(ValidationError, match=r"model.dofmap: a Craig-Bampton component needs the rows"):
        load_interface(tmp_path / "nomap.toml")
    doc["model"]["component"] = "cb"
    (tmp_path / "kind.toml").write_text(dumps(doc))
    with pytest.raises(ValidationError, match=r"model.component: expected 'craig-bampton'"):
        load_interface(tmp_path / "kind.toml")


def test_verify_refuses_more_modes_than_the_component_has(bench, tmp_path, capsys):
    """The quick settings ask 24 Exudyn fixed-interface modes; a component of 9 modes has 9 modal
    DoF: refused before any work, naming the field (exit 2), from its interface or its imported
    mesh; a 30-mode component's mesh is not held to the quarter-of-its-DoF rule of other meshes."""
    from verification.cases import load_case_file
    from verification.cli import main
    from verification.preflight import check_case
    for n in (9, 30):
        assert main(["import", "nastran", "--interface", str(bench["dir"] / f"cb{n}_interface.toml"),
                     "-o", str(tmp_path / f"cb{n}.npz")]) == 0
    capsys.readouterr()
    for structure in (bench["dir"] / "cb9_interface.toml", tmp_path / "cb9.npz"):
        case = cbf.case_file(structure, tmp_path / "case.toml")
        assert main(["verify", "--config", str(case), "--quick", "--out", str(tmp_path / "out")]) == 2
        err = capsys.readouterr().err
        assert "[quick].cb_modes: 24 modes are too many for the Craig-Bampton component" in err
        assert "(the component's 9 modal DoF): expected at most 8" in err
    check_case(load_case_file(cbf.case_file(tmp_path / "cb30.npz", tmp_path / "case30.toml")), quick=True)


@pytest.mark.slow
def test_verify_config_runs_both_formulations_on_the_component(bench, tmp_path):
    """``masv verify --config`` on a case naming the 30-mode component: MASV (modes and exact
    residual of the component) and Exudyn (its linear structure body on the component's mesh) run,
    and every check passes, as on the full deck."""
    import json

    from verification.cli import main
    case = cbf.case_file(bench["dir"] / "cb30_interface.toml", tmp_path / "case.toml")
    rc = main(["verify", "--config", str(case), "--quick", "--out", str(tmp_path / "out"),
               "--json", str(tmp_path / "r.json")])
    res = json.loads((tmp_path / "r.json").read_text())["cases"][0]
    checks = res["checks"]
    assert rc == 0 and not res.get("error")
    assert {c["id"] for c in checks} >= {"V3", "V4", "V5", "V6", "V7", "V8", "V9", "V10"}
    assert all(c["passed"] for c in checks), [c["quantity"] for c in checks if not c["passed"]]
    assert res["settings"]["exudyn_structure_body"] == "linear"


def test_free_component_is_the_free_deck(bench):
    """The same matrices as a free (flight) component, grid 1400 the vehicle interface: K has the
    six rigid-body and two gimbal zero modes, the rigid motion is in K's null space, the rigid-body
    mass is the deck's, and with every mode the elastic eigenvalues are the free deck's."""
    d, hw = bench["dir"], bench["hw"]
    doc = tomllib.loads((d / f"cb{ALL}_interface.toml").read_text())
    doc["boundary"] = "free"
    doc["vehicle_interface"] = doc.pop("clamp")
    cb = import_model(interface_from_dict(doc, base=d))
    full = import_model(interface_from_dict(
        {"format": "nastran", "units": "SI", "boundary": "free",
         "model": {"bulk": str(bench["tied"]["free"]), "matrices": str(bench["tied"]["op4"])},
         "vehicle_interface": {"grid": 1400}, "gimbal": [{"engine": "E1", "grid": 900}],
         "attach": [{"actuator": "E1-pitch", "grid": 800}, {"actuator": "E1-yaw", "grid": 801}]}, base=d))
    free = dataclasses.replace(hw, structure=StructureSpec(file=str(d / "x.toml"), boundary="free"))
    lam = []
    for mesh in (cb, full):
        s = assemble_system(mesh, free)
        w = sla.eigh(s.K.toarray(), s.M.toarray(), eigvals_only=True)
        assert np.sum(np.abs(w) < 1e-8 * w.max()) == s.n_rigid == 8
        lam.append(w[8:30])
    assert np.abs(lam[0] / lam[1] - 1).max() < 1e-8
    s = assemble_system(cb, free)
    R = rigid_body_motion(s)
    assert np.abs(s.K @ R).max() < 1e-12 * abs(s.K).max() * np.abs(R).max()
    m = engine_mass_properties(hw.engines[0]).mass + full.total_mass()
    assert np.diag(vehicle_mass_matrix(s))[:3] == pytest.approx([m] * 3, rel=1e-12)


def test_cli_import_writes_the_component_mesh(bench, tmp_path, capsys):
    """``masv import nastran`` on the component's interface says what it read and writes a mesh
    that reloads to the same matrices."""
    from fem_models.mesh import load_mesh
    from verification.cli import main
    iface = bench["dir"] / "cb30_interface.toml"
    assert main(["import", "nastran", "--interface", str(iface), "-o", str(tmp_path / "cb.npz")]) == 0
    out = capsys.readouterr().out
    assert "MAA/KAA: b-set 4 grids (24 DoF), q-set 30 modes" in out and "30 of 30 modes used" in out
    m = load_mesh(tmp_path / "cb.npz")
    assert abs(m.K - bench["cb"][30].K).max() == 0 and m.node_sets["gimbal:E1"].nodes.size == 3
