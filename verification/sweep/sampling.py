"""Sample points of a sweep: Latin hypercube or Sobol (``scipy.stats.qmc``), seeded, crossed with
the grid parameters (see :mod:`verification.sweep.spec`).

Uniform: ``low + u (high - low)``.  Normal with bounds: the truncated normal's inverse CDF at the
unit sample (``scipy.stats.truncnorm``), so the stratification of the Latin hypercube carries over.
Sobol: scrambled with the seed; its balance properties hold for a power of 2 samples.
"""
from __future__ import annotations

import itertools
import warnings

import numpy as np
from scipy.stats import qmc, truncnorm

from .spec import SweepSpec


def unit_samples(n: int, d: int, method: str, seed: int) -> np.ndarray:
    """(n, d) points in [0, 1)^d."""
    if d == 0:
        return np.zeros((1, 0))
    eng = qmc.LatinHypercube(d, seed=seed) if method == "lhs" else qmc.Sobol(d, scramble=True, seed=seed)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)      # Sobol: n not a power of 2
        return eng.random(n)


def transform(p, u: np.ndarray) -> np.ndarray:
    """Unit samples ``u`` to the values of parameter ``p``."""
    if p.distribution == "uniform":
        return p.low + u * (p.high - p.low)
    a, b = (p.low - p.mean) / p.std, (p.high - p.mean) / p.std
    return truncnorm.ppf(u, a, b, loc=p.mean, scale=p.std)


def sample_table(spec: SweepSpec, samples: int | None = None) -> tuple[tuple, np.ndarray]:
    """``(parameters, values)``: the parameters in column order (grid ones first) and the (N, d)
    values, ``N = prod(grid sizes) * samples`` (``samples`` only with continuous parameters)."""
    n = spec.samples if samples is None else samples
    cont, grid = spec.continuous, spec.grid
    u = unit_samples(n, len(cont), spec.method, spec.seed)
    cv = np.column_stack([transform(p, u[:, k]) for k, p in enumerate(cont)]) if cont else np.zeros((1, 0))
    rows = []
    for g in itertools.product(*(p.values for p in grid)):
        for c in cv:
            rows.append(np.concatenate([np.asarray(g, float), c]))
    return grid + cont, np.array(rows)
