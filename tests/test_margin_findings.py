"""The margin finding of a case: margins are distances from -1 (never negative), so the finding is
a warning against the stated requirement, and instability stays the eigenvalues' critical finding."""
from verification.checks import CaseResult
from verification.suite.stability import margin_findings
from verification.tolerances import REQUIRED_GAIN_MARGIN_DB, REQUIRED_PHASE_MARGIN_DEG


def _findings(rows):
    res = CaseResult("t")
    margin_findings(rows, res)
    return res.findings


def test_margins_above_requirement_give_no_finding():
    assert _findings([["E1-pitch", REQUIRED_GAIN_MARGIN_DB + 0.1, 20.0, REQUIRED_PHASE_MARGIN_DEG + 0.1, 3.0]]) == []


def test_low_gain_margin_is_a_warning_naming_the_actuator():
    (f,) = _findings([["E2-yaw", REQUIRED_GAIN_MARGIN_DB - 0.5, 20.0, 80.0, 3.0]])
    assert f.severity == "warning" and "E2-yaw" in f.text and "gain margin" in f.text and "phase" not in f.text


def test_low_phase_margin_and_infinite_gain_margin():
    (f,) = _findings([["E3-pitch", float("inf"), float("nan"), REQUIRED_PHASE_MARGIN_DEG - 1.0, 3.0]])
    assert f.severity == "warning" and "phase margin" in f.text and "gain margin" not in f.text
