"""Modal data: the contract between the finite element side and MASV (SPEC Section 4.1).

A FEM of engines + thrust structure, with each engine free to rotate about its two gimbal axes,
gives K mass-normalised modes sorted by frequency, the zero-frequency gimbal modes first:

* ``omega`` (K,) rad/s and ``zeta`` (K,) modal damping ratios (paper default 0.005);
* ``gamma`` (K, m): column j is ``gamma_j = (Phi_b_j - Phi_a_j)^T p_j`` (paper Eq. 34 with the sign
  of SPEC 4.1: the generalised force of actuator j is ``+gamma_j f_j``);
* per engine: ``psi_beta`` (3, K) absolute rotation slope of the engine, ``psi_0`` (3, K) rotation
  slope of the structure side of the gimbal, ``phi_0`` (3, K) translation of the gimbal point, mass,
  centre-of-mass offset from the gimbal, thrust and its direction, gimbal stiffness and damping;
* optionally the exact residual flexibility of every mode not in the set: ``R_res`` (m, m) for
  the actuator strokes and ``S_res`` (n_e, 3, m) for the gimbal angles (SPEC 6.4).

Files: :func:`save_modal_data` / :func:`load_modal_data` use a versioned ``.npz`` (format
``masv-modal``, version 1) holding arrays, signal names, units and a provenance record.
"""
from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .files import atomic_path, read_npz
from .validation import (
    ValidationError,
    as_array,
    non_negative,
    matrix_3x3_psd,
    positive_semidefinite,
    unique_names,
    unit_vector,
)

FORMAT_NAME = "masv-modal"
FORMAT_VERSION = 1
STANDARD_GRAVITY = (0.0, 0.0, -9.80665)

UNITS = {
    "omega": "rad/s",
    "zeta": "1",
    "gamma": "m/(kg^0.5 m)  (stroke per unit modal coordinate, mass-normalised modes)",
    "psi_beta": "rad per unit modal coordinate",
    "psi_0": "rad per unit modal coordinate",
    "phi_0": "m per unit modal coordinate",
    "mass": "kg",
    "r_cg": "m",
    "thrust": "N",
    "K_n": "N m/rad",
    "D_n": "N m s/rad",
    "R_res": "m/N",
    "S_res": "rad/N",
    "gravity": "m/s^2",
}


@dataclass(frozen=True)
class EngineModal:
    """Modal slopes and rigid-body data of one engine (SPEC 4.1).

    Parameters
    ----------
    name : str
        Engine name.
    psi_beta, psi_0, phi_0 : array (3, K)
        Engine rotation, structure-side gimbal rotation (rad) and gimbal translation (m) per unit
        modal coordinate.
    mass : float
        Engine mass, kg.
    r_cg : array (3,)
        Centre of mass relative to the gimbal point, global axes, m.
    thrust : float
        Thrust ``F_T``, N (0 for ambient tests).
    u0 : array (3,)
        Unit direction of the thrust force on the vehicle at null.
    axes : array (3, 2)
        The two gimbal axes (pitch, yaw) as unit columns.
    K_n, D_n : array (3, 3)
        Gimbal angular stiffness (N m/rad) and damping (N m s/rad) on the relative rotation: finite,
        symmetric, positive semidefinite (relative tolerance 1e-9).
    """

    name: str
    psi_beta: np.ndarray
    psi_0: np.ndarray
    phi_0: np.ndarray
    mass: float
    r_cg: np.ndarray
    thrust: float = 0.0
    u0: np.ndarray = field(default_factory=lambda: np.array([0.0, 0.0, 1.0]))
    axes: np.ndarray = field(default_factory=lambda: np.array([[0.0, 1.0], [1.0, 0.0], [0.0, 0.0]]))
    K_n: np.ndarray = field(default_factory=lambda: np.zeros((3, 3)))
    D_n: np.ndarray = field(default_factory=lambda: np.zeros((3, 3)))

    def __post_init__(self):
        if not isinstance(self.name, str) or not self.name:
            raise ValidationError("engine.name", f"expected a non-empty string, got {self.name!r}")
        where = f"engines[{self.name}]"
        psi_beta = as_array(f"{where}.psi_beta", self.psi_beta, (3, None))
        K = psi_beta.shape[1]
        object.__setattr__(self, "psi_beta", psi_beta)
        object.__setattr__(self, "psi_0", as_array(f"{where}.psi_0", self.psi_0, (3, K)))
        object.__setattr__(self, "phi_0", as_array(f"{where}.phi_0", self.phi_0, (3, K)))
        object.__setattr__(self, "mass", non_negative(f"{where}.mass", self.mass))
        object.__setattr__(self, "r_cg", as_array(f"{where}.r_cg", self.r_cg, (3,)))
        object.__setattr__(self, "thrust", non_negative(f"{where}.thrust", self.thrust))
        object.__setattr__(self, "u0", unit_vector(f"{where}.u0", self.u0))
        axes = as_array(f"{where}.axes", self.axes, (3, 2))
        for i in range(2):
            if abs(np.linalg.norm(axes[:, i]) - 1) > 1e-9:
                raise ValidationError(f"{where}.axes", f"column {i} is not a unit vector")
        if abs(np.linalg.det(np.column_stack([axes, np.cross(axes[:, 0], axes[:, 1])]))) < 1e-6:
            raise ValidationError(f"{where}.axes", "the two gimbal axes are parallel")
        object.__setattr__(self, "axes", axes)
        object.__setattr__(self, "K_n", matrix_3x3_psd(f"{where}.K_n", self.K_n))
        object.__setattr__(self, "D_n", matrix_3x3_psd(f"{where}.D_n", self.D_n))

    @property
    def psi_tilde(self) -> np.ndarray:
        """Relative rotation slope ``psi_beta - psi_0`` (paper Eq. 25), (3, K)."""
        return self.psi_beta - self.psi_0

    @property
    def n_modes(self) -> int:
        return self.psi_beta.shape[1]


@dataclass(frozen=True)
class ModalData:
    """Mass-normalised modes of engines + structure with actuator and gimbal slopes (SPEC 4.1).

    Parameters
    ----------
    omega : array (K,)
        Modal frequencies, rad/s, non-decreasing, >= 0; the gimbal (rigid) modes first.
    zeta : array (K,)
        Modal damping ratios.
    gamma : array (K, m)
        Modal stroke coefficients, column j for actuator j.
    actuator_names : sequence of str (m)
    actuator_engine : sequence of str (m)
        Name of the engine each actuator drives.
    engines : sequence of EngineModal
    R_res : array (m, m) or None
        Exact residual stroke flexibility of the modes not in the set, m/N (symmetric PSD).
    S_res : array (n_e, 3, m) or None
        Exact residual gimbal-angle flexibility of the modes not in the set, rad/N.
    gravity : array (3,)
        Gravity acceleration, m/s^2.
    rigid_tol_hz : float
        Modes below this frequency are rigid (always dynamic).
    provenance : dict
        Free-form string record of where the data came from.
    n_body_modes : int
        How many of the rigid (zero-frequency) modes are the vehicle's own rigid-body modes (a
        free, flight structure: 6; the test stand's clamped structure: 0) rather than gimbal
        modes.  They are dynamic modes like any other with ``omega = 0`` and ``zeta = 0`` (nothing
        divides by their frequency: only static modes are divided by ``omega^2``); the actuator
        forces are internal, so with the actuators as springs or rigid they stay at zero
        frequency, and the pendulum / load-resonance sets (:attr:`n_gimbal_modes` modes) leave them out.
    n_residual_vectors : int
        How many of the last modes are residual vectors rather than eigenmodes of the full model:
        the static shapes of the gimbal-port loads (SPEC 4.6), M-orthogonal to the computed modes and
        diagonalised with K and M (Nastran's RESVEC), so that the gimbal spring, the gravity and
        thrust torques and ``tau_ext`` reach the structure's compliance exactly at any mode count.
        They are modes like any other for MASV (``gamma``, slopes, ``omega`` from the projected
        eigenproblem, above the highest computed mode); 0 when the data hold eigenmodes only.
    """

    omega: np.ndarray
    zeta: np.ndarray
    gamma: np.ndarray
    actuator_names: tuple
    actuator_engine: tuple
    engines: tuple
    R_res: np.ndarray | None = None
    S_res: np.ndarray | None = None
    gravity: np.ndarray = field(default_factory=lambda: np.array(STANDARD_GRAVITY))
    rigid_tol_hz: float = 1e-3
    provenance: dict = field(default_factory=dict)
    n_body_modes: int = 0
    n_residual_vectors: int = 0

    def __post_init__(self):
        omega = as_array("omega", self.omega, (None,))
        K = omega.shape[0]
        if K == 0:
            raise ValidationError("omega", "expected at least one mode")
        if np.any(omega < 0):
            raise ValidationError("omega", f"frequencies must be >= 0, smallest is {omega.min():.3e} rad/s")
        if np.any(np.diff(omega) < 0):
            k = int(np.argmax(np.diff(omega) < 0))
            raise ValidationError("omega", f"modes must be sorted by frequency; mode {k + 1} is below mode {k}")
        object.__setattr__(self, "omega", omega)
        zeta = as_array("zeta", self.zeta, (K,))
        if np.any(zeta < 0):
            raise ValidationError("zeta", "damping ratios must be >= 0")
        object.__setattr__(self, "zeta", zeta)
        gamma = as_array("gamma", self.gamma, (K, None))
        m = gamma.shape[1]
        if m == 0:
            raise ValidationError("gamma", "expected at least one actuator column")
        object.__setattr__(self, "gamma", gamma)
        names = unique_names("actuator_names", self.actuator_names)
        if len(names) != m:
            raise ValidationError("actuator_names", f"expected {m} names (columns of gamma), got {len(names)}")
        object.__setattr__(self, "actuator_names", names)
        engines = tuple(self.engines)
        for e in engines:
            if not isinstance(e, EngineModal):
                raise ValidationError("engines", f"expected EngineModal items, got {type(e).__name__}")
            if e.n_modes != K:
                raise ValidationError(f"engines[{e.name}].psi_beta", f"expected {K} modal columns, got {e.n_modes}")
        engine_names = unique_names("engines.name", [e.name for e in engines])
        object.__setattr__(self, "engines", engines)
        act_eng = tuple(self.actuator_engine)
        if len(act_eng) != m:
            raise ValidationError("actuator_engine", f"expected {m} engine names, got {len(act_eng)}")
        for a, e in zip(names, act_eng):
            if e not in engine_names:
                raise ValidationError("actuator_engine", f"actuator {a!r} drives unknown engine {e!r}; engines: {list(engine_names)}")
        object.__setattr__(self, "actuator_engine", act_eng)
        if self.R_res is not None:
            R_res = as_array("R_res", self.R_res, (m, m))
            positive_semidefinite("R_res", R_res, rtol=1e-8)
            object.__setattr__(self, "R_res", R_res)
        if self.S_res is not None:
            object.__setattr__(self, "S_res", as_array("S_res", self.S_res, (len(engines), 3, m)))
        object.__setattr__(self, "gravity", as_array("gravity", self.gravity, (3,)))
        object.__setattr__(self, "rigid_tol_hz", non_negative("rigid_tol_hz", self.rigid_tol_hz))
        if not isinstance(self.provenance, dict):
            raise ValidationError("provenance", "expected a dict of strings")
        object.__setattr__(self, "provenance", {str(k): str(v) for k, v in self.provenance.items()})
        n_rigid = self.n_rigid
        if n_rigid == 0:
            raise ValidationError("omega", "expected the gimbal (zero-frequency) modes first, found none")
        nb = self.n_body_modes
        if isinstance(nb, (bool, np.bool_)) or not isinstance(nb, (int, np.integer)) or not 0 <= nb < n_rigid:
            raise ValidationError("n_body_modes", f"expected an integer 0..{n_rigid - 1} (rigid-body modes among the "
                                                  f"{n_rigid} zero-frequency modes), got {nb!r}")
        object.__setattr__(self, "n_body_modes", int(nb))
        nrv = self.n_residual_vectors
        if (isinstance(nrv, (bool, np.bool_)) or not isinstance(nrv, (int, np.integer))
                or not 0 <= nrv <= K - n_rigid):
            raise ValidationError("n_residual_vectors", f"expected an integer 0..{K - n_rigid} (residual vectors among "
                                                        f"the {K - n_rigid} elastic modes), got {nrv!r}")
        object.__setattr__(self, "n_residual_vectors", int(nrv))

    # -- sizes -------------------------------------------------------------------------------
    @property
    def n_modes(self) -> int:
        return self.omega.shape[0]

    @property
    def n_actuators(self) -> int:
        return self.gamma.shape[1]

    @property
    def n_engines(self) -> int:
        return len(self.engines)

    @property
    def n_rigid(self) -> int:
        """Number of leading modes below ``rigid_tol_hz`` (the gimbal modes)."""
        return int(np.sum(self.omega < 2 * np.pi * self.rigid_tol_hz))

    @property
    def n_gimbal_modes(self) -> int:
        """Rigid modes that are not the vehicle's rigid-body modes: the pendulum / load-resonance count."""
        return self.n_rigid - self.n_body_modes

    @property
    def frequencies_hz(self) -> np.ndarray:
        return self.omega / (2 * np.pi)

    @property
    def engine_names(self) -> tuple:
        return tuple(e.name for e in self.engines)

    def engine(self, name: str) -> EngineModal:
        for e in self.engines:
            if e.name == name:
                return e
        raise ValidationError("engine", f"unknown engine {name!r}; engines: {list(self.engine_names)}")

    @property
    def n_eigenmodes(self) -> int:
        """Modes that are eigenmodes of the full model (rigid included): all but the residual vectors."""
        return self.n_modes - self.n_residual_vectors

    def truncated(self, n_modes: int) -> "ModalData":
        """The first ``n_modes`` modes (the residual, if any, no longer exact for the dropped ones;
        residual vectors kept only as far as they are among the first ``n_modes``)."""
        if not self.n_rigid <= n_modes <= self.n_modes:
            raise ValidationError("n_modes", f"expected {self.n_rigid}..{self.n_modes}, got {n_modes}")
        sl = slice(0, n_modes)
        engines = tuple(
            EngineModal(e.name, e.psi_beta[:, sl], e.psi_0[:, sl], e.phi_0[:, sl], e.mass, e.r_cg,
                        e.thrust, e.u0, e.axes, e.K_n, e.D_n)
            for e in self.engines
        )
        return ModalData(self.omega[sl], self.zeta[sl], self.gamma[sl], self.actuator_names,
                         self.actuator_engine, engines, None, None, self.gravity, self.rigid_tol_hz,
                         dict(self.provenance, truncated_to=str(n_modes)), self.n_body_modes,
                         max(0, n_modes - self.n_eigenmodes))


# -- files ------------------------------------------------------------------------------------

def save_modal_data(modal: ModalData, path) -> Path:
    """Write ``modal`` to a versioned ``.npz`` atomically; returns the path."""
    path = Path(path)
    E = modal.engines
    arrays = dict(
        format_name=np.array(FORMAT_NAME),
        format_version=np.array(FORMAT_VERSION),
        units=np.array(json.dumps(UNITS)),
        provenance=np.array(json.dumps(modal.provenance)),
        omega=modal.omega,
        zeta=modal.zeta,
        gamma=modal.gamma,
        actuator_names=np.array(modal.actuator_names),
        actuator_engine=np.array(modal.actuator_engine),
        engine_names=np.array([e.name for e in E]),
        psi_beta=np.array([e.psi_beta for e in E]),
        psi_0=np.array([e.psi_0 for e in E]),
        phi_0=np.array([e.phi_0 for e in E]),
        mass=np.array([e.mass for e in E]),
        r_cg=np.array([e.r_cg for e in E]),
        thrust=np.array([e.thrust for e in E]),
        u0=np.array([e.u0 for e in E]),
        axes=np.array([e.axes for e in E]),
        K_n=np.array([e.K_n for e in E]),
        D_n=np.array([e.D_n for e in E]),
        gravity=modal.gravity,
        rigid_tol_hz=np.array(modal.rigid_tol_hz),
        n_body_modes=np.array(modal.n_body_modes),
        n_residual_vectors=np.array(modal.n_residual_vectors),
    )
    if modal.R_res is not None:
        arrays["R_res"] = modal.R_res
    if modal.S_res is not None:
        arrays["S_res"] = modal.S_res
    with atomic_path(path, suffix=".npz") as tmp:
        np.savez_compressed(tmp, **arrays)
    return path


def load_modal_data(path) -> ModalData:
    """Read and validate a ``masv-modal`` file; errors name the file and the field."""
    path = Path(path)
    required = ["omega", "zeta", "gamma", "actuator_names", "actuator_engine", "engine_names",
                "psi_beta", "psi_0", "phi_0", "mass", "r_cg", "thrust", "u0", "axes", "K_n", "D_n",
                "gravity", "rigid_tol_hz", "provenance"]
    d = read_npz(path, FORMAT_NAME, FORMAT_VERSION, required)
    try:
        return _modal_from_arrays(d)
    except ValidationError as exc:
        raise exc.in_file(path) from exc
    except (ValueError, TypeError, IndexError, KeyError) as exc:
        raise ValidationError(str(path), f"inconsistent modal data ({type(exc).__name__}: {exc})", path=path) from exc


def _modal_from_arrays(d: dict) -> ModalData:
    n_e = len(d["engine_names"])
    for key in ("psi_beta", "psi_0", "phi_0", "mass", "r_cg", "thrust", "u0", "axes", "K_n", "D_n"):
        if d[key].shape[:1] != (n_e,):
            raise ValidationError(key, f"expected {n_e} engine entries, got shape {d[key].shape}")
    engines = tuple(
        EngineModal(str(d["engine_names"][i]), d["psi_beta"][i], d["psi_0"][i], d["phi_0"][i],
                    float(d["mass"][i]), d["r_cg"][i], float(d["thrust"][i]), d["u0"][i], d["axes"][i],
                    d["K_n"][i], d["D_n"][i])
        for i in range(n_e)
    )
    return ModalData(
        omega=d["omega"], zeta=d["zeta"], gamma=d["gamma"],
        actuator_names=[str(s) for s in d["actuator_names"]],
        actuator_engine=[str(s) for s in d["actuator_engine"]],
        engines=engines, R_res=d.get("R_res"), S_res=d.get("S_res"), gravity=d["gravity"],
        rigid_tol_hz=float(d["rigid_tol_hz"]), provenance=json.loads(str(d["provenance"])),
        n_body_modes=int(d["n_body_modes"]) if "n_body_modes" in d else 0,   # absent: a clamped structure
        n_residual_vectors=int(d["n_residual_vectors"]) if "n_residual_vectors" in d else 0,   # absent: eigenmodes only
    )

