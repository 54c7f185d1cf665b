"""ModalData contract (SPEC 4.1): validation naming the field, file round trip, atomic writes."""
import numpy as np
import pytest

from masv.modal_data import EngineModal, ModalData, load_modal_data, save_modal_data
from masv.params import rs25_reference
from masv.validation import ValidationError
from tests.modal_factory import random_modal


def base(rng=None):
    return random_modal(np.random.default_rng(1) if rng is None else rng, n_engines=2, n_elastic=6)


def rebuild(md, **kw):
    d = dict(omega=md.omega, zeta=md.zeta, gamma=md.gamma, actuator_names=md.actuator_names,
             actuator_engine=md.actuator_engine, engines=md.engines, R_res=md.R_res, S_res=md.S_res,
             gravity=md.gravity)
    d.update(kw)
    return ModalData(**d)


def test_round_trip(tmp_path):
    md = base()
    p = save_modal_data(md, tmp_path / "modes.npz")
    back = load_modal_data(p)
    for f in ("omega", "zeta", "gamma", "R_res", "S_res", "gravity"):
        np.testing.assert_array_equal(getattr(back, f), getattr(md, f))
    assert back.actuator_names == md.actuator_names and back.engine_names == md.engine_names
    np.testing.assert_array_equal(back.engines[1].psi_beta, md.engines[1].psi_beta)
    assert back.n_rigid == 4


@pytest.mark.parametrize("field,value", [
    ("omega", lambda md: md.omega[::-1]),                            # unsorted
    ("omega", lambda md: np.where(np.arange(md.n_modes) == 5, np.nan, md.omega)),
    ("omega", lambda md: -md.omega - 1),
    ("zeta", lambda md: md.zeta[:-1]),                               # wrong shape
    ("gamma", lambda md: md.gamma[:, :0]),
    ("actuator_names", lambda md: md.actuator_names[:-1]),           # mismatched names
    ("actuator_names", lambda md: ("a",) * md.n_actuators),           # duplicated
    ("actuator_engine", lambda md: ("E9",) * md.n_actuators),         # unknown engine
    ("R_res", lambda md: md.R_res + np.triu(np.ones_like(md.R_res), 1)),   # non-symmetric
    ("R_res", lambda md: -np.eye(md.n_actuators)),                    # indefinite
    ("S_res", lambda md: md.S_res[:1]),
])
def test_invalid_fields_are_named(field, value):
    md = base()
    with pytest.raises(ValidationError) as exc:
        rebuild(md, **{field: value(md)})
    assert exc.value.field.startswith(field)


def test_engine_fields_are_named():
    md = base()
    e = md.engines[0]
    with pytest.raises(ValidationError, match=r"engines\[E1\].psi_0"):
        EngineModal(e.name, e.psi_beta, e.psi_0[:, :-1], e.phi_0, e.mass, e.r_cg)
    with pytest.raises(ValidationError, match="u0"):
        EngineModal(e.name, e.psi_beta, e.psi_0, e.phi_0, e.mass, e.r_cg, u0=[0, 0, 2.0])
    with pytest.raises(ValidationError, match="axes"):
        EngineModal(e.name, e.psi_beta, e.psi_0, e.phi_0, e.mass, e.r_cg, axes=[[1, 1.0], [0, 0], [0, 0]])


def test_missing_rigid_modes_is_an_error():
    md = base()
    with pytest.raises(ValidationError, match="omega"):
        rebuild(md, omega=md.omega + 10.0)


def test_corrupt_file_and_atomic_overwrite(tmp_path):
    p = tmp_path / "modes.npz"
    p.write_bytes(b"not a zip")
    with pytest.raises(ValidationError, match="modes.npz"):
        load_modal_data(p)
    md = base()
    save_modal_data(md, p)
    good = p.read_bytes()
    class Boom(Exception):
        pass
    bad = rebuild(md)
    object.__setattr__(bad, "provenance", {"x": "y"})
    import masv.modal_data as mod
    orig = mod.np.savez_compressed
    def fail(*a, **k):
        orig(*a, **k)
        raise Boom()
    mod.np.savez_compressed = fail
    try:
        with pytest.raises(Boom):
            save_modal_data(bad, p)
    finally:
        mod.np.savez_compressed = orig
    assert p.read_bytes() == good
    assert [x.name for x in tmp_path.iterdir()] == ["modes.npz"]


def test_wrong_format_version(tmp_path):
    md = base()
    p = save_modal_data(md, tmp_path / "m.npz")
    d = dict(np.load(p))
    d["format_version"] = np.array(99)
    np.savez(tmp_path / "v.npz", **d)
    with pytest.raises(ValidationError, match="format_version"):
        load_modal_data(tmp_path / "v.npz")


def test_actuator_list_mismatch():
    from masv.model import build_masv
    md = base()
    a, _ = rs25_reference()
    with pytest.raises(ValidationError, match="actuators"):
        build_masv(md, [a])
    with pytest.raises(ValidationError, match="actuators"):
        build_masv(md, {"E1-pitch": a})
    with pytest.raises(ValidationError, match="cutoff_hz"):
        build_masv(md, a, cutoff_hz=-1.0)


def _npz_variants(good: bytes, tmp_path):
    import io
    import zipfile
    yield "truncated.npz", good[: len(good) // 2], "npz"
    yield "empty.npz", b"", "npz"
    yield "latin1.npz", "données".encode("latin-1"), "npz"
    flipped = bytearray(good)
    flipped[len(flipped) // 3] ^= 0xFF                     # a corrupt member (CRC / zlib error)
    yield "flipped.npz", bytes(flipped), "npz"
    buf = io.BytesIO()
    np.save(buf, np.zeros(3))
    yield "plain.npy.npz", buf.getvalue(), "not an .npz archive"
    with zipfile.ZipFile(io.BytesIO(good)) as z:
        members = {n: z.read(n) for n in z.namelist()}
    for drop, words in (("omega.npy", "omega"), ("format_name.npy", "format_name"), ("format_version.npy", "format_version")):
        buf = io.BytesIO()
        with zipfile.ZipFile(buf, "w") as z:
            for n, data in members.items():
                if n != drop:
                    z.writestr(n, data)
        yield f"no-{drop}.npz", buf.getvalue(), words


def test_corrupt_truncated_and_incomplete_modal_files_name_the_file(tmp_path):
    p = save_modal_data(base(), tmp_path / "m.npz")
    good = p.read_bytes()
    for name, data, words in _npz_variants(good, tmp_path):
        q = tmp_path / name
        q.write_bytes(data)
        with pytest.raises(ValidationError) as exc:
            load_modal_data(q)
        assert str(q) in str(exc.value) and words in str(exc.value), (name, str(exc.value))
    with pytest.raises(ValidationError, match="not found"):
        load_modal_data(tmp_path / "absent.npz")
    d = dict(np.load(p))
    d["format_version"] = np.array("1")                    # a string is not a version number
    np.savez(tmp_path / "s.npz", **d)
    with pytest.raises(ValidationError, match="format_version"):
        load_modal_data(tmp_path / "s.npz")
    d = dict(np.load(p))
    d["provenance"] = np.array("{not json")
    np.savez(tmp_path / "j.npz", **d)
    with pytest.raises(ValidationError, match="j.npz"):
        load_modal_data(tmp_path / "j.npz")


@pytest.mark.parametrize("key,mat", [
    ("K_n", np.diag([1.0, -1.0, 0.0])),                     # indefinite
    ("D_n", np.array([[1.0, 0.5, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]])),   # not symmetric
    ("K_n", np.full((3, 3), np.inf)),                       # not finite
    ("D_n", np.eye(2)),                                     # not 3x3
])
def test_gimbal_stiffness_and_damping_are_validated(key, mat):
    e = base().engines[0]
    with pytest.raises(ValidationError) as exc:
        EngineModal(e.name, e.psi_beta, e.psi_0, e.phi_0, e.mass, e.r_cg, **{key: mat})
    assert exc.value.field == f"engines[{e.name}].{key}"
