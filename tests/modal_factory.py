"""Synthetic modal data for MASV tests: a physical lumped system with known modes.

``lumped_system`` builds engines as rigid bodies on gimbals plus a few backup-structure masses on
springs, in physical coordinates, and returns both the physical matrices and the ModalData from
its exact eigen-solution, so tests can compare MASV against a direct physical assembly.
"""
from __future__ import annotations

import numpy as np
import scipy.linalg as sla

from masv.modal_data import EngineModal, ModalData


def modal_from_physical(M, K, B, rel_rows, abs_rows, gimbal_rows, engines, names, act_engine,
                        zeta=0.0, n_keep=None, gravity=(0.0, 0.0, 0.0)):
    """Exact modes of (M, K); ``B`` (n, m) stroke columns; per-engine (3, n) rotation/translation rows.

    ``engines``: list of dicts with name, mass, r_cg, thrust, u0, axes, K_n, D_n.
    """
    w2, Phi = sla.eigh(K, M)
    w2 = np.clip(w2, 0, None)
    w2[w2 < 1e-9 * w2.max()] = 0.0
    omega = np.sqrt(w2)
    n = omega.size if n_keep is None else n_keep
    gamma_all = Phi.T @ B
    eng = []
    for i, e in enumerate(engines):
        eng.append(EngineModal(e["name"], abs_rows[i] @ Phi[:, :n], (abs_rows[i] - rel_rows[i]) @ Phi[:, :n],
                               gimbal_rows[i] @ Phi[:, :n], e.get("mass", 0.0), e.get("r_cg", np.zeros(3)),
                               e.get("thrust", 0.0), e.get("u0", [0, 0, 1.0]),
                               e.get("axes", [[0, 1.0], [1.0, 0], [0, 0]]),
                               e.get("K_n", np.zeros((3, 3))), e.get("D_n", np.zeros((3, 3)))))
    R_res = S_res = None
    if n < omega.size:
        g = gamma_all[n:] / omega[n:, None] ** 2
        R_res = gamma_all[n:].T @ g
        S_res = np.array([(rel_rows[i] @ Phi[:, n:]) @ g for i in range(len(engines))])
    return ModalData(omega[:n], np.full(n, zeta), gamma_all[:n], names, act_engine, eng, R_res, S_res,
                     gravity=gravity), Phi, omega


def random_modal(rng, n_engines=2, n_elastic=12, gravity=True, thrust=True, gimbal=True, residual=True):
    """Random but physical modal data: 2 rigid modes per engine then elastic modes, 2 actuators per engine."""
    J = 2 * n_engines + n_elastic
    omega = np.concatenate([np.zeros(2 * n_engines), np.sort(rng.uniform(2 * np.pi * 5, 2 * np.pi * 300, n_elastic))])
    m = 2 * n_engines
    gamma = rng.normal(size=(J, m)) * 0.02
    engines, act_eng, names = [], [], []
    for e in range(n_engines):
        psi_b = rng.normal(size=(3, J)) * 0.01
        psi_0 = rng.normal(size=(3, J)) * 0.002
        psi_0[:, :2 * n_engines] = 0.0
        K_n = np.diag(rng.uniform(0, 5e4, 3)) if gimbal else np.zeros((3, 3))
        D_n = np.diag(rng.uniform(0, 3e3, 3)) if gimbal else np.zeros((3, 3))
        engines.append(EngineModal(f"E{e + 1}", psi_b, psi_0, rng.normal(size=(3, J)) * 0.001,
                                   3400.0, [0.0, 0.0, -1.2], 1.86e6 if thrust else 0.0, [0, 0, 1.0],
                                   [[0, 1.0], [1.0, 0], [0, 0]], K_n, D_n))
        for ax in ("pitch", "yaw"):
            names.append(f"E{e + 1}-{ax}")
            act_eng.append(f"E{e + 1}")
    R_res = S_res = None
    if residual:
        X = rng.normal(size=(m, m)) * 1e-5
        R_res = X @ X.T * 1e-4 + np.eye(m) * 1e-9
        S_res = rng.normal(size=(n_engines, 3, m)) * 1e-9
    return ModalData(omega, np.full(J, 0.005), gamma, names, act_eng, engines, R_res, S_res,
                     gravity=(0, 0, -9.80665) if gravity else (0, 0, 0))
