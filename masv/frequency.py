"""Fast frequency response of a MASV model exploiting its structure (``benchmarks/frf.py`` times it).

The modal part is diagonal, so its transfer from generalised loads to modal slopes is
``T(s) = [E_pos; s E_vel] diag(1/(s^2 + 2 zeta omega s + omega^2)) E_in``: one matrix product over
the modes per frequency block, O(J n_w n_v).  The port part (hydraulics and every static term) is a
small dense system ``P(s)``.  Closing the interconnection ``w = T v``, ``v = P_vw w + P_ve u`` is a
small solve per frequency:

    w = (I - T P_vw)^-1 T P_ve u,     y = P_yw w + P_ye u   (solved as one bordered system).

The rigid (gimbal) modes are kept as explicit unknowns of that small solve (their ``1/s^2`` would
cost digits at low frequency).  Static (residual) modes only change the constant port matrices, so
thousands of them cost nothing per frequency.  :func:`dense_frequency_response` is the plain ``C (sI - A)^-1 B + D`` reference.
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


def _row_basis(U: np.ndarray, tol: float = 1e-12) -> np.ndarray:
    """Orthonormal basis (r, n) of the row space of ``U``; rows are normalised first so that the
    rank decision does not depend on the units of each row."""
    norms = np.linalg.norm(U, axis=1)
    U = U[norms > 0] / norms[norms > 0, None]
    if U.size == 0:
        return np.zeros((0, U.shape[1]))
    _, sv, Vt = np.linalg.svd(U, full_matrices=False)
    return Vt[: int(np.sum(sv > tol * sv[0]))]


def port_response(model: MasvModel, port: PortSystem, s: np.ndarray, in_idx, out_idx) -> np.ndarray:
    """Structured response of the interconnection of ``model``'s modes with ``port`` at points ``s``
    (:func:`prepare_port_response` evaluated once)."""
    return prepare_port_response(model, port, in_idx, out_idx)(s)


def prepare_port_response(model: MasvModel, port: PortSystem, in_idx, out_idx):
    """``evaluate(s) -> H[s, out, in]``: the structured response of :func:`port_response` with every
    frequency-independent part (the subspace compression, the modal products, the constant blocks
    of the bordered system) computed once, so that a root search calling it point by point
    (``masv.margins.loop_margins``) pays only the per-frequency solve.  The same arithmetic as a
    single call: the values are identical.

    ``in_idx``/``out_idx`` index the port's external inputs/outputs.  First the modal slopes ``w``
    and loads ``v`` are compressed to the subspaces the port actually uses for the selected
    signals (an orthonormal change of basis, exact).  The elastic modes are eliminated through their
    diagonal transfer ``T_e(s)``; the rigid (gimbal) modes, whose ``1/s^2`` would make that
    elimination lose digits at low frequency, stay explicit unknowns of a small bordered system per
    frequency with the port states ``x`` and the slopes ``w`` (``v = C_v x + D_vw w + D_vu u``), with
    ``s_r(s) = diag(s^2 + 2 zeta_k omega_k s + omega_k^2)`` (``s^2`` for exact zero-frequency modes).
    The rigid modes are those of :attr:`masv.modal_data.ModalData.n_rigid` (below ``rigid_tol_hz``)::

        (sI - A) x                    - B_w w                = B_u u
        -E_r C_v x   + s_r(s) eta_r   - E_r D_vw w           = E_r D_vu u
        -T_e C_v x   - S_r(s) eta_r   + (I - T_e D_vw) w     = T_e D_vu u
    """
    nw, nv, nwp = port.n_w, port.n_v, port.n_w_pos
    in_cols = nw + np.asarray(in_idx, int)
    out_rows = nv + np.asarray(out_idx, int)
    Bw, Bu = port.B[:, :nw], port.B[:, in_cols]
    Cv, Cy = port.C[:nv], port.C[out_rows]
    Dvw, Dvu = port.D[:nv, :nw], port.D[:nv][:, in_cols]
    Dyw, Dyu = port.D[out_rows][:, :nw], port.D[out_rows][:, in_cols]
    use_w = np.vstack([Bw, Dvw, Dyw])
    Rp, Rv = _row_basis(use_w[:, :nwp]), _row_basis(use_w[:, nwp:])
    Lv = _row_basis(np.hstack([Cv, Dvw, Dvu]).T).T                   # (nv, r_v): range of v
    r_p, r_wv, r_v = Rp.shape[0], Rv.shape[0], Lv.shape[1]
    R = np.zeros((r_p + r_wv, nw))
    R[:r_p, :nwp], R[r_p:, nwp:] = Rp, Rv
    E_out = np.vstack([Rp @ model.E_pos, Rv @ model.E_vel])           # (r_w, J)
    is_vel = np.arange(r_p + r_wv) >= r_p
    E_in = model.E_in @ Lv                                            # (J, r_v)
    Bw, Dyw = Bw @ R.T, Dyw @ R.T
    Cv, Dvw, Dvu = Lv.T @ Cv, Lv.T @ Dvw @ R.T, Lv.T @ Dvu
    # the rigid (gimbal) modes as ModalData defines them (below rigid_tol_hz, the leading modes of
    # the dynamic set): a user modal file with 1e-6 rad/s "rigid" modes keeps them explicit too
    rigid = np.arange(model.omega.size) < model.modal.n_rigid
    ela = ~rigid
    w2_r, d_r = model.omega[rigid] ** 2, model.damping[rigid]
    r_w, n_r, n_x, n_in = E_out.shape[0], int(rigid.sum()), port.A.shape[0], len(in_idx)
    Pm = (E_out[:, ela, None] * E_in[None, ela, :]).transpose(1, 0, 2).reshape(int(ela.sum()), r_w * r_v)
    Er_out, Er_in = E_out[:, rigid], E_in[rigid]
    ox, orr, ow = 0, n_x, n_x + n_r
    N = ow + r_w
    base = np.zeros((N, N), complex)
    base[ox:orr, ox:orr] = -port.A
    base[ox:orr, ow:] = -Bw
    base[orr:ow, ox:orr] = -Er_in @ Cv
    base[orr:ow, ow:] = -Er_in @ Dvw
    base[ow:, ow:] = np.eye(r_w)
    rhs = np.zeros((N, n_in), complex)
    rhs[ox:orr] = Bu
    rhs[orr:ow] = Er_in @ Dvu
    CvDv = np.hstack([Cv, Dvw, Dvu])                                  # (r_v, n_x + r_w + n_in)
    eye_x, eye_r = np.eye(n_x), np.eye(n_r)
    n_out = len(out_idx)
    omega2_e, damping_e = model.omega[ela] ** 2, model.damping[ela]

    # the single-frequency path of a root search (most calls): 2-D arrays, no per-call broadcast
    # copies; the same operations as _solve_block on one frequency
    x_diag = (np.arange(ox, orr), np.arange(ox, orr))
    r_diag = (np.arange(orr, ow), np.arange(orr, ow))
    base_x = base[x_diag].copy()
    Er_out_c = Er_out.astype(complex)

    def evaluate(s: np.ndarray) -> np.ndarray:
        s = np.atleast_1d(s)
        if s.size == 1:
            return _solve_one(complex(s[0]))[None]
        out = np.empty((s.size, n_out, n_in), complex)
        for lo in range(0, s.size, _BLOCK):
            out[lo:lo + _BLOCK] = _solve_block(s[lo:lo + _BLOCK])
        return out

    def _solve_one(sv):
        g = 1.0 / (sv ** 2 + damping_e * sv + omega2_e)
        T = (g @ Pm).reshape(r_w, r_v)
        T[is_vel, :] *= sv
        TC = T @ CvDv
        M = base.copy()
        M[x_diag] = base_x + sv
        M[r_diag] = sv ** 2 + d_r * sv + w2_r
        Sr = Er_out_c.copy()
        Sr[is_vel, :] *= sv
        M[ow:, orr:ow] = -Sr
        M[ow:, ox:orr] = -TC[:, :n_x]
        M[ow:, ow:] -= TC[:, n_x:n_x + r_w]
        r = rhs.copy()
        r[ow:] = TC[:, n_x + r_w:]
        X = np.linalg.solve(M, r)
        return Cy @ X[ox:orr] + Dyw @ X[ow:] + Dyu

    def _solve_block(sb):
        nb = sb.size
        g = 1.0 / (sb[:, None] ** 2 + damping_e * sb[:, None] + omega2_e)
        T = (g @ Pm).reshape(nb, r_w, r_v)
        T[:, is_vel, :] *= sb[:, None, None]
        TC = T @ CvDv                                                 # (nb, r_w, n_x + r_w + n_in)
        Mb = np.broadcast_to(base, (nb, N, N)).copy()
        Mb[:, ox:orr, ox:orr] += sb[:, None, None] * eye_x
        Mb[:, orr:ow, orr:ow] = (sb[:, None] ** 2 + d_r * sb[:, None] + w2_r)[:, :, None] * eye_r
        Sr = np.broadcast_to(Er_out, (nb, r_w, n_r)).astype(complex)
        Sr[:, is_vel, :] *= sb[:, None, None]
        Mb[:, ow:, orr:ow] = -Sr
        Mb[:, ow:, ox:orr] = -TC[:, :, :n_x]
        Mb[:, ow:, ow:] -= TC[:, :, n_x:n_x + r_w]
        rb = np.broadcast_to(rhs, (nb, N, n_in)).copy()
        rb[:, ow:] = TC[:, :, n_x + r_w:]
        X = np.linalg.solve(Mb, rb)
        return Cy @ X[:, ox:orr] + Dyw @ X[:, ow:] + Dyu

    return evaluate


def dense_frequency_response(A, B, C, D, freqs_hz) -> np.ndarray:
    """Reference ``C (sI - A)^-1 B + D`` by one dense LU solve per frequency, shape (n_f, n_out, n_in)."""
    f = _frequencies(freqs_hz)
    A, B, C, D = (np.asarray(x, float) for x in (A, B, C, D))
    n = A.shape[0]
    out = np.empty((f.size, C.shape[0], B.shape[1]), complex)
    for i, fi in enumerate(f):
        out[i] = C @ np.linalg.solve(2j * np.pi * fi * np.eye(n) - A, B) + D
    return out


def balanced_frequency_response(A, B, C, D, freqs_hz) -> np.ndarray:
    """``C (sI - A)^-1 B + D`` of a dense, badly scaled model, shape (n_f, n_out, n_in).

    The state matrix is balanced once (``scipy.linalg.matrix_balance``: a diagonal similarity by
    powers of two, ``A_b = T^-1 A T``, exact in floating point) and the response is
    ``(C T) (sI - A_b)^-1 (T^-1 B) + D`` by one LU solve per frequency.  This is the project's own
    solve for models such as the Exudyn linearisation (entries from 1e-7 to 1e10): its result does
    not depend on which optional packages python-control finds (slycot's unbalanced Hessenberg
    method loses tens of dB on such models)."""
    import scipy.linalg as sla

    f = _frequencies(freqs_hz)
    A, B, C, D = (np.asarray(x, float) for x in (A, B, C, D))
    Ab, T = sla.matrix_balance(A, permute=False, separate=True)
    t = T[0]                                         # the diagonal of T (scaling vector)
    Bb, Cb = B / t[:, None], C * t[None, :]
    n = A.shape[0]
    out = np.empty((f.size, C.shape[0], B.shape[1]), complex)
    for i, fi in enumerate(f):
        out[i] = Cb @ np.linalg.solve(2j * np.pi * fi * np.eye(n) - Ab, Bb) + D
    return out


#: :func:`eigen_frequency_response` falls back to :func:`balanced_frequency_response` when its
#: check against direct solves shows a relative error above this (or the eigenvector matrix has a
#: condition number above :data:`EIGEN_MAX_COND`).
EIGEN_RTOL = 1e-9
EIGEN_MAX_COND = 1e10
#: Frequencies of the grid checked by a direct solve: the ones closest (relative to the pole's
#: modulus) to a pole, where an eigenvalue error matters most, and as many spread over the grid.
EIGEN_CHECKS = 4


#: Frequency blocks of :func:`_modal_sum` hold at most this many bytes of temporaries (well inside
#: the 2 MiB L2 cache of a core here): the whole grid at once made a (n_f, n, n_in) complex
#: temporary of 37 MB on the core stage (4,000 frequencies, 72 states, 8 inputs), streamed through
#: memory, which two concurrent sweep samples compete for.
MODAL_BLOCK_BYTES = 256 * 1024


def _modal_sum(Cm, lam, Bm, D, s) -> tuple[np.ndarray, np.ndarray]:
    """``H[f] = Cm diag(1 / (s_f - lam)) Bm + D`` and ``near[f] = min_k |s_f - lam_k| / |lam_k|``.

    ``H[f, (o, i)] = sum_k g[f, k] P[k, (o, i)]`` with ``g = 1 / (s - lam)`` and the modal
    products ``P[k, (o, i)] = Cm[o, k] Bm[k, i]`` formed once: one well-shaped matrix product per
    frequency block (:data:`MODAL_BLOCK_BYTES` of ``g``), written straight into ``H``."""
    n_f, n, n_out, n_in = s.size, lam.size, Cm.shape[0], Bm.shape[1]
    P = (Cm.T[:, :, None] * Bm[:, None, :]).reshape(n, n_out * n_in)
    blk = max(1, MODAL_BLOCK_BYTES // (16 * n))
    H = np.empty((n_f, n_out * n_in), complex)
    near = np.empty(n_f)
    inv_mod = 1.0 / np.maximum(np.abs(lam), 1e-300)
    g = np.empty((blk, n), complex)
    a = np.empty((blk, n))
    for lo in range(0, n_f, blk):
        b = min(blk, n_f - lo)
        gb, ab = g[:b], a[:b]
        np.subtract(s[lo:lo + b, None], lam[None, :], out=gb)
        np.abs(gb, out=ab)
        ab *= inv_mod
        np.min(ab, axis=1, out=near[lo:lo + b])
        np.divide(1.0, gb, out=gb)
        np.matmul(gb, P, out=H[lo:lo + b])
    H = H.reshape(n_f, n_out, n_in)
    H += D
    return H, near


def eigen_frequency_response(A, B, C, D, freqs_hz, rtol: float = EIGEN_RTOL) -> tuple[np.ndarray, dict]:
    """``C (sI - A)^-1 B + D`` from ONE eigendecomposition of the balanced state matrix.

    ``A_b = T^-1 A T = V diag(lambda) V^-1`` (``T`` as in :func:`balanced_frequency_response`), so
    ``H(s) = (C T V) diag(1/(s - lambda)) (V^-1 T^-1 B) + D``: O(n^3) once, then O(n n_out n_in)
    per frequency instead of an O(n^3) LU per frequency.  The result is checked against the
    balanced direct solve at ``2 EIGEN_CHECKS`` grid frequencies (the ones nearest a pole relative
    to its modulus, where an eigenvalue error is amplified by ``|lambda| / |s - lambda|``, and as
    many spread over the grid); above ``rtol`` (largest entry error over the largest entry at that
    frequency) or with ``cond(V) > EIGEN_MAX_COND`` (a nearly defective matrix) every frequency is
    solved directly instead.

    Returns ``(H, info)``: ``H`` of shape (n_f, n_out, n_in); ``info`` with ``method``
    ("eigen" or "direct"), ``cond_V``, ``check_rel_error`` and ``check_hz``.
    """
    import scipy.linalg as sla

    f = _frequencies(freqs_hz)
    A, B, C, D = (np.asarray(x, float) for x in (A, B, C, D))
    Ab, T = sla.matrix_balance(A, permute=False, separate=True)
    t = T[0]
    Bb, Cb = B / t[:, None], C * t[None, :]
    lam, V = np.linalg.eig(Ab)
    cond = float(np.linalg.cond(V))
    s = 2j * np.pi * f
    info = {"cond_V": cond, "check_hz": [], "check_rel_error": float("nan")}
    if np.isfinite(cond) and cond <= EIGEN_MAX_COND:
        Bm = np.linalg.solve(V, Bb.astype(complex))
        Cm = Cb @ V
        H, near = _modal_sum(Cm, lam, Bm, D, s)
        pick = set(np.argsort(near)[:EIGEN_CHECKS].tolist())
        pick |= set(np.linspace(0, f.size - 1, EIGEN_CHECKS).round().astype(int).tolist())
        pick = sorted(pick)
        Hd = balanced_frequency_response(A, B, C, D, f[pick])
        err = max(float(np.abs(H[k] - Hd[j]).max() / max(np.abs(Hd[j]).max(), 1e-300)) for j, k in enumerate(pick))
        info.update(check_hz=[float(f[k]) for k in pick], check_rel_error=err)
        if err <= rtol:
            info["method"] = "eigen"
            return H, info
    info["method"] = "direct"
    return balanced_frequency_response(A, B, C, D, f), info
