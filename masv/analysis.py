"""Derived quantities of a MASV model (SPEC 4.3): pendulum and load-resonance modes, loop breaks,
closed-loop transfers, step responses, piston antiresonance, closed-loop eigenvalues."""
from __future__ import annotations

from dataclasses import dataclass

import control
import numpy as np
from scipy.optimize import minimize_scalar
from scipy.signal import argrelmin

from . import signals
from .frequency import _frequencies, _indices, frequency_response, port_response, prepare_port_response
from .margins import Margins, loop_margins
from .model import MasvModel, loop_port, port_system
from .validation import ValidationError


@dataclass(frozen=True)
class ModeSet:
    """Undamped modes of a stiffness ``K`` on the dynamic modal coordinates (unit modal mass)."""

    frequencies_hz: np.ndarray      # (n,) ascending
    shapes: np.ndarray              # (J, n) modal-coordinate shapes
    stroke_participation: np.ndarray  # (n, m): |Gamma^T phi| normalised per mode
    dominant_actuator: tuple        # per mode, the actuator with the largest stroke


def _modes(K: np.ndarray, gamma: np.ndarray, names, n: int | None, project=None, n_body: int = 0) -> ModeSet:
    if project is not None:          # constrained problem on the null space N (orthonormal)
        K = project.T @ K @ project
    w2, V = np.linalg.eig(K)
    order = np.argsort(w2.real)
    # a free vehicle's rigid-body modes (ModalData.n_body_modes) stay at zero frequency with the
    # actuators as springs or rigid (the actuator forces are internal): the lowest n_body, left out
    order = order[n_body:]
    w2, V = w2.real[order], V[:, order].real
    if project is not None:
        V = project @ V
    if n is not None:
        w2, V = w2[:n], V[:, :n]
    f = np.sqrt(np.clip(w2, 0, None)) / (2 * np.pi)
    part = np.abs(gamma.T @ V).T
    norm = part.max(axis=1, keepdims=True)
    part = part / np.where(norm > 0, norm, 1.0)
    dom = tuple(names[int(i)] for i in np.argmax(part, axis=1))
    return ModeSet(f, V, part, dom)


def pendulum_modes(model: MasvModel, n: int | None = None) -> ModeSet:
    """Modes with the actuators frozen (``x_i = 0``): ``Omega^2 + K_tilde + Gamma K_0 Gamma^T`` (SPEC 4.3);
    with the loaded condensation ``Omega_d^2 + K_tilde_dd - K_tilde_ds A^-1 K_tilde_sd + Gamma_in K_0 Gamma_out^T``
    (SPEC 4.5).

    With ``n=None`` all J modes; the pendulum modes are the ``n_gimbal_modes`` lowest.  A free
    vehicle's zero-frequency rigid-body modes (``modal.n_body_modes``) are left out.
    """
    G_in, G_out = model.gamma_in, model.gamma_out
    K = model.stiffness_condensed() + G_in @ model.K_0 @ G_out.T
    return _modes(K, G_out, model.actuator_names, n, n_body=model.modal.n_body_modes)


def load_resonance_modes(model: MasvModel, n: int | None = None, *, rtol: float = 1e-12) -> ModeSet:
    """Modes with rigid actuators (``K_ac -> inf``): stiffness ``Gamma C_s^-1 Gamma^T``, or the
    constraint ``Gamma^T eta = 0`` on directions where ``C_s`` vanishes (SPEC 4.3)."""
    G, G_in = model.gamma_out, model.gamma_in
    K = model.stiffness_condensed()
    C = model.C_s
    if np.array_equal(C, C.T):
        lam, U = np.linalg.eigh(C)
        V = U
    else:                                 # loaded condensation (SPEC 4.5): C_s = U diag(lam) V^T
        U, lam, Vt = np.linalg.svd(C)
        V = Vt.T
    big = lam > rtol * max(lam.max(initial=0.0), 1e-300)
    if np.any(big):
        # x_a = Gamma_out^T eta + C_s f = 0  ->  f = -C_s^+ Gamma_out^T eta, load Gamma_in f
        K = K + G_in @ V[:, big] @ np.diag(1 / lam[big]) @ U[:, big].T @ G.T
    project = None
    if np.any(~big):
        Gc = G @ U[:, ~big]               # constraint Gc^T eta = 0
        _, sv, Vt = np.linalg.svd(Gc.T)
        rank = int(np.sum(sv > 1e-12 * max(sv.max(initial=0.0), 1e-300)))
        project = Vt[rank:].T
    return _modes(K, G, model.actuator_names, n, project, n_body=model.modal.n_body_modes)


def pendulum_frequencies_hz(model: MasvModel) -> np.ndarray:
    """The ``n_gimbal_modes`` pendulum frequencies, Hz."""
    return pendulum_modes(model, model.modal.n_gimbal_modes).frequencies_hz


def load_resonance_frequencies_hz(model: MasvModel) -> np.ndarray:
    """The ``n_gimbal_modes`` load-resonance frequencies, Hz."""
    return load_resonance_modes(model, model.modal.n_gimbal_modes).frequencies_hz


@dataclass(frozen=True)
class Eigenvalue:
    value: complex
    frequency_hz: float
    damping_ratio: float


def closed_loop_eigenvalues(model: MasvModel, ev=None) -> list[Eigenvalue]:
    """Eigenvalues of the closed servo loops, sorted by natural frequency (one of each conjugate pair).

    ``ev``: the eigenvalues of ``model.ss.A`` when the caller already has them (computed here
    otherwise)."""
    ev = np.linalg.eigvals(model.ss.A) if ev is None else np.asarray(ev, complex)
    ev = ev[ev.imag >= -1e-9 * np.maximum(abs(ev), 1)]
    ev = ev[np.argsort(abs(ev))]
    out = []
    for z in ev:
        wn = abs(z)
        out.append(Eigenvalue(complex(z), wn / (2 * np.pi), float(-z.real / wn) if wn > 0 else 1.0))
    return out


def rigid_body_eigenvalues(ev, n_body_modes: int, rigid_tol_hz: float) -> np.ndarray:
    """Mask (n,) of the closed-loop eigenvalues ``ev`` that are a free vehicle's rigid-body motion.

    Each of the ``n_body_modes`` rigid-body modes (``ModalData.n_body_modes``) is a double
    integrator that the servo loops do not reach (the actuator forces are internal), so the state
    matrix keeps ``2 n_body_modes`` eigenvalues at zero: a Jordan block, which rounding splits
    into a cluster of size ~sqrt(eps) (MASV ~1e-6 rad/s, a finite-difference linearisation
    ~1e-4), some with a positive real part.  They are the ``2 n_body_modes`` smallest in modulus,
    counted only when below ``2 pi rigid_tol_hz``; marginal stability of the rigid body is physics,
    not an instability."""
    ev = np.asarray(ev, complex)
    mask = np.zeros(ev.size, bool)
    n = 2 * int(n_body_modes)
    if n:
        idx = np.argsort(np.abs(ev))[:n]
        mask[idx] = np.abs(ev[idx]) < 2 * np.pi * rigid_tol_hz
    return mask


def unstable_eigenvalues(model: MasvModel, tol: float = 1e-9) -> list[complex]:
    """Eigenvalues with positive real part (an unstable parameter set is a finding to report); a
    free vehicle's rigid-body eigenvalues (:func:`rigid_body_eigenvalues`) are not counted."""
    ev = np.linalg.eigvals(model.ss.A)
    ev = ev[~rigid_body_eigenvalues(ev, model.modal.n_body_modes, model.modal.rigid_tol_hz)]
    return [complex(z) for z in ev if z.real > tol * max(abs(z), 1.0)]


def _actuator_index(model: MasvModel, actuator) -> int:
    names = model.actuator_names
    if isinstance(actuator, (int, np.integer)):
        if not 0 <= actuator < len(names):
            raise ValidationError("actuator", f"index {actuator} out of range 0..{len(names) - 1}")
        return int(actuator)
    if actuator not in names:
        raise ValidationError("actuator", f"unknown actuator {actuator!r}; known: {list(names)}")
    return names.index(actuator)


def loop_break_response(model: MasvModel, actuator, freqs_hz) -> np.ndarray:
    """``L_j(j w)``: valve feedback torque ``k_fb x_a + k_d z_d'`` of actuator j per unit torque injected
    at its summing junction, with every other loop closed (paper Figure 5, SPEC 4.3)."""
    j = _actuator_index(model, actuator)
    port = loop_port(model, j)
    m = model.modal.n_actuators
    n_in = port.n_ext_in
    n_out = port.n_ext_out
    f = np.atleast_1d(np.asarray(freqs_hz, float))
    H = port_response(model, port, 2j * np.pi * f, [n_in - m + j], [n_out - m + j])
    return H[:, 0, 0]


def loop_break_evaluator(model: MasvModel, actuator):
    """``L(freqs_hz) -> L_j(j w)``: :func:`loop_break_response` with the loop-broken port and the
    frequency-independent part of the structured solve built once (``prepare_port_response``), for
    the root searches of the margins; the same values as :func:`loop_break_response`."""
    j = _actuator_index(model, actuator)
    port = loop_port(model, j)
    m = model.modal.n_actuators
    ev = prepare_port_response(model, port, [port.n_ext_in - m + j], [port.n_ext_out - m + j])
    return lambda freqs_hz: ev(2j * np.pi * np.atleast_1d(np.asarray(freqs_hz, float)))[:, 0, 0]


def frequency_response_evaluator(model: MasvModel, inputs=None, outputs=None):
    """``H(freqs_hz) -> H[f, out, in]``: :func:`masv.frequency.frequency_response` of the given
    signals with the frequency-independent part built once (for searches point by point)."""
    ev = prepare_port_response(model, model.port, _indices(model.ss.input_labels, inputs, "inputs"),
                               _indices(model.ss.output_labels, outputs, "outputs"))
    return lambda freqs_hz: ev(2j * np.pi * _frequencies(freqs_hz))


class LoopBreaks:
    """Every actuator's loop break from ONE structured solve per frequency (SPEC 4.3).

    ``G(s)`` (m x m) is the transfer from the injected valve torques ``u_inj`` to the feedback
    torques ``FB = k_fb x_a + k_d z_d'`` with every valve loop broken.  Closing the loops
    ``k != j`` (``u_k = -FB_k``) and leaving ``j`` broken gives, with ``P`` the other loops,

        L_j = G_jj - G_jP (I + G_PP)^-1 G_Pj           (the Schur complement of I + G in j)

    the same ``L_j`` as :func:`loop_break_response` (one port per broken loop, one solve each), for
    one bordered solve with m right-hand sides and m small (m-1) solves per frequency instead of m
    bordered solves.  The two agree to rounding (``tests/test_sweep_metrics.py``).  ``G(j w)`` of
    a frequency grid is kept, so the margins of every actuator on the same grid share it.
    """

    def __init__(self, model: MasvModel):
        m = model.modal.n_actuators
        port = port_system(model.modal, model.actuators, model.partition, model.K_0,
                           loop_signals=True, broken=tuple(range(m)), structural_beta=model.structural_beta,
                           static_loaded=model.static_loaded)         # the same port as loop_port's
        self.m = m
        self._model, self._port = model, port
        self._G = prepare_port_response(model, port, [port.n_ext_in - m + k for k in range(m)],
                                        [port.n_ext_out - m + k for k in range(m)])
        self._grid = (None, None)
        self.grid_method = ""           # how the last margin grid was evaluated ("eigen" or "structured")

    def open_loops(self, freqs_hz) -> np.ndarray:
        """``G[f, out, in]`` with every loop broken (the last grid's values are kept)."""
        f = np.atleast_1d(np.asarray(freqs_hz, float))
        key, G = self._grid
        if key is not None and key.shape == f.shape and np.array_equal(key, f):
            return G
        G = self._G(2j * np.pi * f)
        if f.size > 1:
            self._grid = (f.copy(), G)
        return G

    def response(self, actuator: int, freqs_hz) -> np.ndarray:
        """``L_j(j w)`` of actuator index ``actuator`` at ``freqs_hz``."""
        G = self.open_loops(freqs_hz)
        j = actuator
        P = [k for k in range(self.m) if k != j]
        if not P:
            return G[:, j, j]
        I_GPP = np.eye(len(P)) + G[:, P][:, :, P]
        x = np.linalg.solve(I_GPP, G[:, P, j][:, :, None])[:, :, 0]
        return G[:, j, j] - np.einsum("fk,fk->f", G[:, j, P], x)

    def eigen_grid(self, freqs_hz):
        """``G`` on a grid from ONE eigendecomposition of the dense all-loops-broken model
        (:func:`masv.frequency.eigen_frequency_response`, checked against direct solves; None
        when that check fails and it would solve every frequency directly)."""
        from .frequency import eigen_frequency_response
        from .model import assemble_dense

        md, port, m = self._model, self._port, self.m
        A, B, C, D = assemble_dense(md.omega, md.damping, md.E_in, md.E_pos, md.E_vel, port)
        H, info = eigen_frequency_response(A, B[:, -m:], C[-m:], D[-m:, -m:], freqs_hz)
        return H if info["method"] == "eigen" else None

    def margins(self, actuator: int, f_min_hz=0.01, f_max_hz=1000.0, n=4000) -> Margins:
        """:func:`loop_break_margins` of ``actuator`` on the same grid.

        The grid only brackets the crossings: it is evaluated from one eigendecomposition
        (:meth:`eigen_grid`, shared by every actuator), and every crossing is then solved by
        ``brentq`` on the structured response (:meth:`response` at single frequencies), so the
        margins are those of the structured solve.  If the eigen grid is refused by its check, or
        disagrees with the structured response about a sign at a bracket's end (``brentq``
        raises), the grid is the structured one, as in :func:`loop_break_margins`."""
        f = np.geomspace(f_min_hz, f_max_hz, n)
        key, G = self._grid
        if not (key is not None and key.shape == f.shape and np.array_equal(key, f)):
            G = self.eigen_grid(f)
            self._grid = (f.copy(), G) if G is not None else (None, None)
            self.grid_method = "eigen" if G is not None else "structured"
        if self.grid_method == "eigen":
            try:
                return loop_margins(lambda x: self.response(actuator, x), f)
            except ValueError:                       # a bracket's sign differs: the structured grid
                self._grid, self.grid_method = (None, None), "structured"
        return loop_margins(lambda x: self.response(actuator, x), f)


def loop_break_margins(model: MasvModel, actuator, f_min_hz=0.01, f_max_hz=1000.0, n=4000) -> Margins:
    """Gain/phase margins of the loop break of one actuator."""
    f = np.geomspace(f_min_hz, f_max_hz, n)
    return loop_margins(loop_break_evaluator(model, actuator), f)


def closed_loop_response(model: MasvModel, freqs_hz, outputs=None, inputs=None) -> np.ndarray:
    """Closed-loop transfers, e.g. ``x_a[j]/i_c[k]`` and ``beta_pitch[e]/i_c[k]`` incl. cross-coupling."""
    return frequency_response(model, freqs_hz, inputs=inputs, outputs=outputs)


def piston_antiresonance_hz(model: MasvModel, actuator, band_hz=(1.0, 40.0), n=2000) -> float:
    """Frequency of the deepest notch of ``|x_a,j / i_c,j|`` in ``band_hz`` (paper Section 2, Figure 7).

    The notch is the local minimum with the largest prominence (depth below the lower neighbouring
    maximum, in dB), refined by a bounded 1-D minimisation of ``log|G|``.  NaN if there is none.
    """
    j = _actuator_index(model, actuator)
    name = model.actuator_names[j]
    ins = [signals.command(name)]
    outs = [signals.actuator_signal("x_a", name)]

    H = frequency_response_evaluator(model, ins, outs)
    return _deepest_notch_hz(lambda x: 20 * np.log10(np.abs(H(np.atleast_1d(x))[:, 0, 0])), band_hz, n)


def piston_antiresonances_hz(model: MasvModel, band_hz=(1.0, 40.0), n=2000) -> list[float]:
    """:func:`piston_antiresonance_hz` of every actuator, with every ``i_c`` as input and every
    ``x_a`` as output (the diagonal is used): the search grid from one eigendecomposition
    (:func:`masv.frequency.eigen_frequency_response`, checked; it only chooses the notch and its
    bracket), the minimisation on the structured solve (one setup for every actuator)."""
    from .frequency import eigen_frequency_response

    names = model.actuator_names
    ins = _indices(model.ss.input_labels, [signals.command(a) for a in names], "inputs")
    outs = _indices(model.ss.output_labels, [signals.actuator_signal("x_a", a) for a in names], "outputs")
    H = frequency_response_evaluator(model, [model.ss.input_labels[i] for i in ins],
                                     [model.ss.output_labels[o] for o in outs])
    f = np.geomspace(band_hz[0], band_hz[1], n)
    # the grid only picks the deepest notch and its bracket: from one checked eigendecomposition
    # of the closed loop (else the structured solve); the notch itself is refined on the latter
    A, B, C, D = (np.asarray(x) for x in (model.ss.A, model.ss.B, model.ss.C, model.ss.D))
    Hg, info = eigen_frequency_response(A, B[:, ins], C[outs], D[np.ix_(outs, ins)], f)
    Hg = Hg if info["method"] == "eigen" else H(f)
    grid = 20 * np.log10(np.abs(np.diagonal(Hg, axis1=1, axis2=2)))      # (n, m)

    def mag_db(j):
        return lambda x: grid[:, j] if np.shape(x) == f.shape and np.array_equal(x, f) else \
            20 * np.log10(np.abs(H(np.atleast_1d(x))[:, j, j]))

    return [_deepest_notch_hz(mag_db(j), band_hz, n) for j in range(len(names))]


def _deepest_notch_hz(mag_db, band_hz, n) -> float:
    """The notch search of :func:`piston_antiresonance_hz` on ``mag_db(f_hz_array) -> dB``."""
    f = np.geomspace(band_hz[0], band_hz[1], n)
    g = mag_db(f)
    mins = argrelmin(g)[0]
    if mins.size == 0:
        return float("nan")
    best, best_prom = None, -np.inf
    for i in mins:
        left = g[:i].max() if i > 0 else g[i]
        right = g[i + 1:].max() if i + 1 < g.size else g[i]
        prom = min(left, right) - g[i]
        if prom > best_prom:
            best, best_prom = i, prom
    lo, hi = f[max(best - 1, 0)], f[min(best + 1, f.size - 1)]
    res = minimize_scalar(lambda x: mag_db(x)[0], bounds=(lo, hi), method="bounded",
                          options={"xatol": 1e-10 * f[best]})
    return float(res.x)


def step_response(model: MasvModel, input_name: str, outputs=None, t_end: float = 1.0, n: int = 2001,
                  amplitude: float = 1.0):
    """Response to a step of ``amplitude`` on ``input_name`` (A for ``i_c``): ``(t, y[n_out, n_t], names)``."""
    ii = model.ss.input_labels
    if input_name not in ii:
        raise ValidationError("input_name", f"unknown input {input_name!r}; known: {ii}")
    oo = list(model.ss.output_labels) if outputs is None else list(outputs)
    for o in oo:
        if o not in model.ss.output_labels:
            raise ValidationError("outputs", f"unknown output {o!r}")
    sub = model.ss[[model.ss.output_labels.index(o) for o in oo], ii.index(input_name)]
    t = np.linspace(0.0, t_end, n)
    r = control.forced_response(sub, T=t, U=amplitude * np.ones_like(t))
    y = np.atleast_2d(r.outputs)
    return t, y, oo


def transmission_zeros(A, b, c, d=0.0) -> np.ndarray:
    """Finite transmission zeros (rad/s) of the SISO system ``(A, b, c, d)``.

    The zeros are the finite generalised eigenvalues of the Rosenbrock pencil
    ``([A b; c d], [I 0; 0 0])`` (scipy's QZ), computed here rather than by python-control, whose
    ``zeros`` switches to slycot's algorithm when slycot is installed (the digits then depend on the
    installation)."""
    import scipy.linalg as sla

    A = np.asarray(A, float)
    n = A.shape[0]
    b = np.asarray(b, float).reshape(n, 1)
    c = np.asarray(c, float).reshape(1, n)
    P = np.block([[A, b], [c, np.full((1, 1), float(d))]])
    E = np.zeros_like(P)
    E[:n, :n] = np.eye(n)
    w = sla.eigvals(P, E)
    return np.sort_complex(w[np.isfinite(w)])
