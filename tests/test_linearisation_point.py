"""The Exudyn linearisation point (``multibody.linearize``).

V8 compares MASV with Exudyn linearised at the reference configuration with the equilibrium's
preload; the loaded-equilibrium linearisation differs by the preload effect, which must vanish
without loads and grow in proportion to them (the deformation and the actuator preload forces are
linear in the load), measured here on the single engine with a follower thrust and no gravity.
"""
import dataclasses

import numpy as np
import pytest

from fem_models.configs import load_config
from fem_models.structures import build_structure
from multibody.exudyn_model import build_exudyn_model
from multibody.linearize import linearized_parts, spring_eigenfrequencies_hz


@pytest.fixture(scope="module")
def preload_change():
    hw = load_config("single-engine")
    mesh = build_structure(hw)
    out = {}
    for T in (0.0, 2e6, 4e6):
        h = dataclasses.replace(hw, gravity=np.zeros(3), engines=tuple(dataclasses.replace(e, thrust=T) for e in hw.engines))
        m = build_exudyn_model(mesh, h, n_modes=4)
        ref = spring_eigenfrequencies_hz(m, 4, parts=linearized_parts(m, point="reference"))
        eq = spring_eigenfrequencies_hz(m, 4, parts=linearized_parts(m, point="equilibrium", recompute_equilibrium=False))
        out[T] = (ref, eq - ref)
    return out


def test_without_loads_both_points_are_the_same(preload_change):
    ref, d = preload_change[0.0]
    assert np.max(np.abs(d) / ref) < 1e-9


def test_preload_effect_is_proportional_to_the_thrust(preload_change):
    """Measured: -1.7e-5 / -9.1e-5 relative on the two gimbal modes at 4 MN, half that at 2 MN."""
    d2, d4 = preload_change[2e6][1][:2], preload_change[4e6][1][:2]
    assert np.all(np.abs(d4) > 1e-6 * preload_change[4e6][0][:2])       # measurable
    np.testing.assert_allclose(d4 / d2, 2.0, rtol=0.05)
