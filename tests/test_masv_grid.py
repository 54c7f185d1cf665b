"""The adaptive frequency grid resolves lightly damped peaks that a uniform grid misses."""
import numpy as np
import pytest

from masv.grid import adaptive_response
from masv.validation import ValidationError


def resonance(f_n, zeta):
    return lambda f: 1.0 / (1.0 - (f / f_n) ** 2 + 2j * zeta * f / f_n)


@pytest.mark.parametrize("f_n, zeta", [(10.37, 1e-3), (47.1, 5e-3), (3.3, 2e-4)])
def test_lightly_damped_peak_resolved_to_a_tenth_of_a_db(f_n, zeta):
    H = resonance(f_n, zeta)
    peak_db = 20 * np.log10(1.0 / (2 * zeta * np.sqrt(1 - zeta**2)))      # exact peak of a damped oscillator
    n0 = 60
    uniform = np.geomspace(1.0, 100.0, n0)
    miss = peak_db - 20 * np.log10(np.abs(H(uniform))).max()
    f, Ha = adaptive_response(H, 1.0, 100.0, n0, max_db=0.5, max_deg=5.0)
    got = 20 * np.log10(np.abs(Ha)).max()
    assert miss > 3.0                                   # the uniform grid of the same start size misses it
    assert abs(got - peak_db) < 0.1
    assert np.all(np.diff(f) > 0) and f[0] == 1.0 and f[-1] == 100.0
    assert f.size < 2000                                # refinement is local, not uniform


def test_smooth_response_is_not_refined():
    f, _ = adaptive_response(lambda f: 1.0 / (1.0 + 1j * f / 5.0), 0.1, 100.0, 200)
    assert f.size == 200


def test_band_is_validated():
    with pytest.raises(ValidationError, match="band"):
        adaptive_response(resonance(1, 0.1), 10.0, 1.0)
