"""Comparison helpers: eigenvalue matching, frequency-response differences, time-history RMS."""
from __future__ import annotations

import numpy as np
from scipy.optimize import linear_sum_assignment


def upper_eigenvalues(ev, f_max_hz: float) -> np.ndarray:
    """Eigenvalues with Im >= 0 and natural frequency below ``f_max_hz``, sorted by frequency."""
    ev = np.asarray(ev, complex)
    ev = ev[(ev.imag >= -1e-9 * np.maximum(np.abs(ev), 1.0)) & (np.abs(ev) < 2 * np.pi * f_max_hz)]
    return ev[np.argsort(np.abs(ev))]


def match_eigenvalues(ref, other):
    """Pair each eigenvalue of ``ref`` with one of ``other`` minimising the total relative distance
    (Hungarian assignment).  Returns ``(ref_sel, other_sel)`` of equal length."""
    ref, other = np.asarray(ref, complex), np.asarray(other, complex)
    if ref.size == 0 or other.size == 0:
        return ref[:0], other[:0]
    cost = np.abs(ref[:, None] - other[None, :]) / np.maximum(np.abs(ref[:, None]), 1e-12)
    r, c = linear_sum_assignment(cost)
    order = np.argsort(np.abs(ref[r]))
    return ref[r][order], other[c][order]


def damping_ratio(z: complex) -> float:
    w = abs(z)
    return float(-z.real / w) if w > 0 else 1.0


def response_differences(H_ref, H, dynamic_range_db: float):
    """Largest magnitude (dB) and phase (deg) differences of two responses over the points where
    ``|H_ref|`` is within ``dynamic_range_db`` of its peak.  Returns ``(db, deg, n_points)``."""
    H_ref, H = np.asarray(H_ref), np.asarray(H)
    mag = np.abs(H_ref)
    keep = mag >= mag.max() * 10 ** (-dynamic_range_db / 20)
    if not np.any(keep):
        return np.nan, np.nan, 0
    db = np.abs(20 * np.log10(np.abs(H[keep]) / mag[keep]))
    deg = np.abs(np.degrees(np.angle(H[keep] / H_ref[keep])))
    return float(db.max()), float(deg.max()), int(keep.sum())


def rms_of_peak(y_ref, y) -> float:
    """RMS of the difference divided by the peak magnitude of the reference."""
    y_ref, y = np.asarray(y_ref, float), np.asarray(y, float)
    peak = np.max(np.abs(y_ref))
    return float(np.sqrt(np.mean((y - y_ref) ** 2)) / peak) if peak > 0 else np.inf


def tet10_volume(nodes: np.ndarray, conn: np.ndarray) -> float:
    """Volume of isoparametric Tet10 elements (Abaqus C3D10 node order) by a degree-3 exact rule.

    ``det J`` of a quadratic tetrahedron is a cubic polynomial, so Keast's 5-point rule integrates it
    exactly; curved (mid-node displaced) elements are measured as the FE mass matrix sees them.
    """
    pts = np.array([[0.25, 0.25, 0.25]] + [[1 / 6, 1 / 6, 1 / 6]] * 4)
    pts[2, 0] = pts[3, 1] = pts[4, 2] = 0.5
    wts = np.array([-4 / 5] + [9 / 20] * 4) / 6.0
    X = nodes[conn]                                   # (ne, 10, 3)
    vol = np.zeros(conn.shape[0])
    for (r, s, t), w in zip(pts, wts):
        L = np.array([1 - r - s - t, r, s, t])
        # dN/d(r,s,t) of the 10 quadratic shape functions
        dL = np.array([[-1, -1, -1], [1, 0, 0], [0, 1, 0], [0, 0, 1]], float)
        dN = np.zeros((10, 3))
        for i in range(4):
            dN[i] = (4 * L[i] - 1) * dL[i]
        for k, (i, j) in enumerate([(0, 1), (1, 2), (2, 0), (0, 3), (1, 3), (2, 3)]):
            dN[4 + k] = 4 * (L[i] * dL[j] + L[j] * dL[i])
        J = np.einsum("eni,nj->eij", X, dN)          # (ne, 3, 3)
        vol += w * np.linalg.det(J)
    return float(np.sum(np.abs(vol)))
