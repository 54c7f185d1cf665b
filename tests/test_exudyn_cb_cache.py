"""The Craig-Bampton basis cache of the Exudyn model: reused only for the same content,
and a model built from the cache is the model computed afresh."""
from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from fem_models.configs import load_config
from fem_models.mesh import to_exudyn_fem
from fem_models.structures import build_structure
from multibody import exudyn_model as em
from multibody.linearize import spring_eigenfrequencies_hz


@pytest.fixture(scope="module")
def hw():
    return load_config("single-engine")


@pytest.fixture(scope="module")
def mesh(hw):
    return build_structure(hw, maxh=0.3)


def _key(mesh, hw, n_modes=4, static_modes="RBE2", fem=None):
    fem = fem or to_exudyn_fem(mesh)
    ns = {s["Name"]: s for s in fem.nodeSets}
    names = [f"gimbal:{e.name}" for e in hw.engines] + [f"attach:{a.name}" for a in hw.actuators]
    return em._cb_key(fem, np.asarray(ns["clamp"]["NodeNumbers"]), [ns[n]["NodeNumbers"] for n in names],
                      [ns[n]["NodeWeights"] for n in names], n_modes, static_modes)


def test_key_changes_with_what_the_basis_depends_on(mesh, hw):
    base = _key(mesh, hw)
    assert _key(mesh, hw) == base                                   # same content, same key
    assert _key(mesh, hw, n_modes=5) != base
    assert _key(mesh, hw, static_modes="RBE3") != base
    fem = to_exudyn_fem(mesh)
    fem.stiffnessMatrix = fem.stiffnessMatrix * (1 + 1e-12)         # a stiffer material
    assert _key(mesh, hw, fem=fem) != base
    assert _key(build_structure(hw, maxh=0.35), hw) != base         # another mesh


def test_model_from_the_cache_is_the_model_computed_afresh(mesh, hw):
    """Loads do not enter the basis: the unloaded model reuses the loaded one's basis, and its
    spring eigenfrequencies equal those of a model whose basis was computed with an empty cache."""
    em._CB_CACHE.clear()
    em.build_exudyn_model(mesh, hw, n_modes=4)
    assert len(em._CB_CACHE) == 1
    h0 = dataclasses.replace(hw, gravity=np.zeros(3), engines=tuple(dataclasses.replace(e, thrust=0.0)
                                                                     for e in hw.engines))
    cached = em.build_exudyn_model(mesh, h0, n_modes=4)
    assert len(em._CB_CACHE) == 1                                   # reused, not recomputed
    em._CB_CACHE.clear()
    fresh = em.build_exudyn_model(mesh, h0, n_modes=4)
    assert np.array_equal(cached.fem.modeBasis["matrix"], fresh.fem.modeBasis["matrix"])
    assert np.array_equal(spring_eigenfrequencies_hz(cached, 4), spring_eigenfrequencies_hz(fresh, 4))
    # the cached arrays are copies: editing a model's basis leaves the cache intact
    cached.fem.modeBasis["matrix"][:] = 0.0
    again = em.build_exudyn_model(mesh, h0, n_modes=4)
    assert np.array_equal(again.fem.modeBasis["matrix"], fresh.fem.modeBasis["matrix"])


def test_skew_matrix_is_exudyns_bit_for_bit():
    """The vectorised skew matrices of the reduced-order interface equal Exudyn's loops exactly
    (signs of zero included), and ``[v]x w = v x w`` node by node."""
    from exudyn.rigidBodyUtilities import ComputeSkewMatrix

    rng = np.random.default_rng(12)
    for v in (rng.standard_normal(30), rng.standard_normal((30, 7)), np.array([0.0, 1.0, -2.0, 3.0, 0.0, 0.0]),
              np.zeros((6, 2)), [1.0, 2.0, 3.0]):
        a, b = ComputeSkewMatrix(np.asarray(v) if not isinstance(v, list) else v), em.skew_matrix(v)
        assert a.shape == b.shape and np.array_equal(a, b) and np.array_equal(np.signbit(a), np.signbit(b))
    v, w = rng.standard_normal(12), rng.standard_normal(3)
    np.testing.assert_allclose(em.skew_matrix(v) @ w, np.cross(v.reshape(4, 3), w).ravel(), rtol=1e-14)
    import exudyn.FEM as exu_fem
    with em._fast_skew():
        assert exu_fem.ComputeSkewMatrix is em.skew_matrix
    assert exu_fem.ComputeSkewMatrix is ComputeSkewMatrix            # restored
