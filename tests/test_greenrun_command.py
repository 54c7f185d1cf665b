"""``masv greenrun``: input checked before any model is built; the term set and
the term-by-term table obey their definitions (each term alone, all together, thrust = hot-fire
linear minus ambient linear; the sum of the terms plus the interaction is the all-on shift)."""
from __future__ import annotations

import math

import pytest

from fem_models.hardware.nonlinear import (
    BearingElasticity,
    Deadband,
    GimbalFriction,
    Nonlinear,
)
from masv.validation import ValidationError
from verification import greenrun as G


@pytest.mark.parametrize("argv, field", [
    (["--amplitudes", "5e-5,x"], "--amplitudes"),
    (["--amplitudes", "2e-4,5e-5"], "--amplitudes"),          # not increasing
    (["--amplitudes", "-1e-4"], "--amplitudes"),
    (["--actuator", "E9-pitch"], "--actuator"),
    (["--nonlinear", "/nonexistent/nl.toml"], "--nonlinear"),
    (["--case", "core-stage-hotfire", "--case", "core-stage-ambient"], "--case"),   # three cases
])
def test_greenrun_bad_input_exits_2_naming_the_field(tmp_path, capsys, argv, field):
    from verification.cli import main

    rc = main(["greenrun", "--case", "single-engine", "--quick", "--out", str(tmp_path / "o")] + argv)
    assert rc == 2
    assert field in capsys.readouterr().err
    assert not (tmp_path / "o").exists()


def test_nonlinear_file_strict_and_named(tmp_path):
    p = tmp_path / "nl.toml"
    p.write_text('[nonlinear.friction]\ncoulomb_torque = "1e3"\nvelocity_scale = 1e-3\n')
    with pytest.raises(ValidationError) as e:
        G.read_nonlinear(p)
    assert e.value.field.endswith("nonlinear.friction.coulomb_torque")
    assert not G.read_nonlinear(G.DEFAULT_NONLINEAR).off


def test_terms_are_each_element_alone_and_all_together():
    nl = Nonlinear(friction=GimbalFriction(1e3, 1e-3), deadband=Deadband(5e-5),
                   bearing=BearingElasticity(5e7, 20.0, 1.0))
    t = G.terms(nl)
    assert list(t) == ["linear", "friction", "deadband", "bearing", "all"]
    assert t["linear"].off and t["all"] == nl
    assert t["deadband"] == Nonlinear(deadband=nl.deadband)
    assert list(G.terms(Nonlinear(deadband=nl.deadband))) == ["linear", "deadband"]


def _rows(f_exu, f_masv, amps):
    return [{"amplitude_A": a, "exudyn_notch_hz": f_exu(a), "masv_df_notch_hz": f_masv(a)} for a in amps]


def test_explanation_table_adds_up():
    amps, res = _two_cases()
    t = G.explanation(res, amps, "amb")
    c = t["columns"]
    for row in t["rows"]:
        r = dict(zip(c, row))
        terms = r["thrust Hz"] + r["friction Hz"] + r["bearing Hz"]
        assert r["sum of terms Hz"] == pytest.approx(terms)
        assert r["sum of terms Hz"] + r["interaction Hz"] == pytest.approx(r["all on: shift Hz"])
        if r["case"] == "hot":
            assert r["thrust Hz"] == pytest.approx(0.3 if r["source"] == "Exudyn" else 0.25)
    s = G.shift_table(res, amps, "amb", "hot")
    assert s["rows"][0][3] == pytest.approx(7.9 - (7.4 + 0.1))
    assert math.isfinite(s["rows"][1][6])


def _two_cases():
    amps = (1e-4, 1e-3)
    return amps, {
        "amb": {"linear": _rows(lambda a: 9.0, lambda a: 9.1, [1e-4]),
                "friction": _rows(lambda a: 9.0 + 1e-5 / a, lambda a: 9.1 + 2e-5 / a, amps),
                "bearing": _rows(lambda a: 7.5, lambda a: 7.6, [1e-4]),
                "all": _rows(lambda a: 7.4 + 1e-5 / a, lambda a: 7.5, amps)},
        "hot": {"linear": _rows(lambda a: 9.3, lambda a: 9.35, [1e-4]),
                "friction": _rows(lambda a: 9.3, lambda a: 9.35, amps),
                "bearing": _rows(lambda a: 7.7, lambda a: 7.8, [1e-4]),
                "all": _rows(lambda a: 7.9, lambda a: 7.9, amps)}}


def test_shift_parts_sum_to_the_ambient_against_hot_fire_shift():
    """thrust + the change of each element's term + the change of the interaction = the all-on
    shift between the cases (an identity of the definitions), per amplitude and source."""
    amps, res = _two_cases()
    sp = G.shift_parts(res, amps, "amb", "hot")
    st = G.shift_table(res, amps, "amb", "hot")
    c = sp["columns"]
    assert c[2] == "thrust Hz" and c[-1] == "shift Hz"
    for row in sp["rows"]:
        r = dict(zip(c, row))
        assert sum(row[2:-1]) == pytest.approx(r["shift Hz"], abs=1e-12)
        k = amps.index(r["amplitude A"])
        assert r["shift Hz"] == pytest.approx(st["rows"][k][3 if r["source"] == "Exudyn" else 6], abs=1e-12)
        assert r["thrust Hz"] == pytest.approx(0.3 if r["source"] == "Exudyn" else 0.25)
        assert r["bearing Hz"] == pytest.approx((7.7 - 9.3) - (7.5 - 9.0) if r["source"] == "Exudyn"
                                                else (7.8 - 9.35) - (7.6 - 9.1))


def test_explanation_in_words_names_the_largest_term_and_whether_the_terms_add():
    amps, res = _two_cases()
    text = G.explain(res, amps, "amb", "hot", accuracy_hz=0.01)
    assert len(text) == 2 * 2 * 2 + 2 * 2          # case x amplitude x source, then amplitude x source
    first = text[0]                                  # amb, 1e-4, Exudyn: bearing -1.5, friction +0.1, all -1.5
    assert "largest term is the bearing (-1.500 Hz)" in first and "do not add" in first
    amb_e_high = text[1]                             # 1e-3 A: friction +0.01 (unresolved), interaction -0.01
    assert "(unresolved)" in amb_e_high
    sp = G.shift_parts(res, amps, "amb", "hot")
    for t, row in zip(text[-4:], sp["rows"]):
        parts = dict(zip(sp["columns"][2:-1], row[2:-1]))
        top = max(parts, key=lambda k: abs(parts[k]))
        assert f"made by the {top[:-3]} ({parts[top]:+.3f} Hz)" in t and f"{row[-1]:+.3f} Hz" in t


def test_identification_accuracy_is_the_largest_linear_misfit():
    amps, res = _two_cases()
    assert G.identification_accuracy_hz(res) == 0.0
    res["amb"]["linear"][0]["exudyn_linearised_notch_hz"] = 9.0125
    res["hot"]["bearing"][0]["exudyn_linearised_notch_hz"] = 7.69
    assert G.identification_accuracy_hz(res) == pytest.approx(0.0125)
