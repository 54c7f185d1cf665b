"""Fast frequency response of a MASV model exploiting its structure (``shared/notes/performance.md``).

The modal part is diagonal, so its transfer from generalised loads to modal slopes is
``T(s) = [E_pos; s E_vel] diag(1/(s^2 + 2 zeta omega s + omega^2)) E_in``: one matrix product over
the modes per frequency block, O(J n_w n_v).  The port part (hydraulics and every static term) is a
small dense system ``P(s)``.  Closing the interconnection ``w = T v``, ``v = P_vw w + P_ve u`` is a
small solve per frequency:

    w = (I - T P_vw)^-1 T P_ve u,     y = P_yw w + P_ye u.

Static (residual) modes only change the constant port matrices, so thousands of them cost nothing
per frequency.  :func:`dense_frequency_response` is the plain ``C (sI - A)^-1 B + D`` reference.
"""
from __future__ import annotations

import numpy as np

from .model import MasvModel, PortSystem
from .validation import ValidationError, as_array

_BLOCK = 128


def _indices(labels, wanted, field):
    labels = list(labels)
    if wanted is None:
        return list(range(len(labels)))
    if isinstance(wanted, str):
        wanted = [wanted]
    idx = []
    for name in wanted:
        if name not in labels:
            raise ValidationError(field, f"unknown signal {name!r}; known: {labels}")
        idx.append(labels.index(name))
    return idx


def _frequencies(freqs_hz):
    f = as_array("freqs_hz", np.atleast_1d(np.asarray(freqs_hz, float)), (None,))
    if np.any(f <= 0):
        raise ValidationError("freqs_hz", "frequencies must be > 0 Hz (the rigid modes have poles at 0)")
    return f


def frequency_response(model: MasvModel, freqs_hz, inputs=None, outputs=None) -> np.ndarray:
    """Complex frequency response ``H[f, out, in]`` of ``model`` (structured solve).

    Parameters
    ----------
    model : MasvModel
    freqs_hz : array_like
        Frequencies, Hz (> 0).
    inputs, outputs : list of str or None
        Signal names of ``model.ss`` (``masv.signals``); None selects all.

    Returns
    -------
    ndarray, complex, shape (n_freq, n_out, n_in)
    """
    f = _frequencies(freqs_hz)
    ii = _indices(model.ss.input_labels, inputs, "inputs")
    oo = _indices(model.ss.output_labels, outputs, "outputs")
    return port_response(model, model.port, 2j * np.pi * f, ii, oo)


def port_response(model: MasvModel, port: PortSystem, s: np.ndarray, in_idx, out_idx) -> np.ndarray:
    """Structured response of the interconnection of ``model``'s modes with ``port`` at points ``s``.

    ``in_idx``/``out_idx`` index the port's external inputs/outputs.
    """
    nw, nv, nwp = port.n_w, port.n_v, port.n_w_pos
    in_cols = nw + np.asarray(in_idx, int)
    out_rows = nv + np.asarray(out_idx, int)
    # Restrict to the modal slopes and loads the selected signals actually use.
    Bw, Dw = port.B[:, :nw], port.D[:, :nw]
    rows_used = np.concatenate([np.arange(nv), out_rows])
    w_act = np.flatnonzero(np.any(Bw != 0, axis=0) | np.any(Dw[rows_used] != 0, axis=0))
    v_act = np.flatnonzero(np.any(port.C[:nv] != 0, axis=1)
                           | np.any(port.D[:nv][:, np.concatenate([w_act, in_cols])] != 0, axis=1))
    E_out = np.vstack([model.E_pos, model.E_vel])[w_act]            # (n_wa, J)
    is_vel = w_act >= nwp
    E_in = model.E_in[:, v_act]                                      # (J, n_va)
    J = model.omega.size
    Pm = (E_out[:, :, None] * E_in[None, :, :]).transpose(1, 0, 2).reshape(J, -1)
    n_wa, n_va = w_act.size, v_act.size

    A = port.A
    n_x = A.shape[0]
    Bsel = np.hstack([port.B[:, w_act], port.B[:, in_cols]])
    Csel = np.vstack([port.C[v_act], port.C[out_rows]])
    Dsel = np.vstack([port.D[v_act], port.D[out_rows]])[:, np.concatenate([w_act, in_cols])]
    out = np.empty((s.size, len(out_idx), len(in_idx)), complex)
    eye_x = np.eye(n_x)
    eye_w = np.eye(n_wa)
    for lo in range(0, s.size, _BLOCK):
        sb = s[lo:lo + _BLOCK]
        # port transfer P(s) = C (sI - A)^-1 B + D
        if n_x:
            X = np.linalg.solve(sb[:, None, None] * eye_x - A, np.broadcast_to(Bsel, (sb.size,) + Bsel.shape))
            P = Csel @ X + Dsel
        else:
            P = np.broadcast_to(Dsel, (sb.size,) + Dsel.shape).astype(complex)
        P_vw, P_ve = P[:, :n_va, :n_wa], P[:, :n_va, n_wa:]
        P_yw, P_ye = P[:, n_va:, :n_wa], P[:, n_va:, n_wa:]
        # modal transfer T(s)
        g = 1.0 / (sb[:, None] ** 2 + model.damping * sb[:, None] + model.omega**2)   # (nb, J)
        T = (g @ Pm).reshape(sb.size, n_wa, n_va)
        T[:, is_vel, :] *= sb[:, None, None]
        W = np.linalg.solve(eye_w - T @ P_vw, T @ P_ve)
        out[lo:lo + sb.size] = P_yw @ W + P_ye
    return out


def dense_frequency_response(A, B, C, D, freqs_hz) -> np.ndarray:
    """Reference ``C (sI - A)^-1 B + D`` by one dense LU solve per frequency, shape (n_f, n_out, n_in)."""
    f = _frequencies(freqs_hz)
    A, B, C, D = (np.asarray(x, float) for x in (A, B, C, D))
    n = A.shape[0]
    out = np.empty((f.size, C.shape[0], B.shape[1]), complex)
    for i, fi in enumerate(f):
        out[i] = C @ np.linalg.solve(2j * np.pi * fi * np.eye(n) - A, B) + D
    return out
