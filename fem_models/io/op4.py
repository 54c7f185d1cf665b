"""Vectorised OP4 "bigmat" binary reader and writer for large sparse real matrices.

pyyeti's ``op4`` module is the reference (and reads/writes every OP4 variant), but its sparse
paths loop in Python per column and per string (its writer also densifies each column): measured
on this machine, 38 s to read a 13,662-DoF pair and 53 s to write a 4,578-DoF pair, which rules
out the 200,000-DoF models of the benchmark.  This module handles exactly ONE layout, the one
:func:`pyyeti.nastran.op4.write` produces with ``sparse="bigmat"`` for real matrices and Nastran
writes for ``OUTPUT4 ... BIGMAT``: sequential Fortran records, 4-byte little-endian integers,
real double precision (type 2):

* header record (24 bytes): ``ncol, -nrow, form, type, name (8 characters)``;
* one record per column with data: ``icol, 0, nwords`` then strings ``L+1, irow, values`` with
  ``L = 2 x (number of values)`` words (contiguous non-zeros of the column starting at ``irow``);
* end record: ``ncol+1, 1, 2, sqrt(2)`` (pyyeti's closing record).

Any other layout (ASCII, big-endian, 8-byte integers, single precision, complex, dense or
non-bigmat) is handed to pyyeti by :func:`read`.  The tests check that this writer's bytes equal
pyyeti's, that pyyeti reads them back, and that this reader agrees with pyyeti on the same files.
"""
from __future__ import annotations

import struct
from pathlib import Path


import numpy as np
import scipy.sparse as sp

_END = 2 ** 0.5


def _runs(A: sp.csc_matrix):
    """Strings of contiguous rows in each column: (col, start index into data, row0, length)."""
    A = A.tocsc()
    A.sort_indices()
    A.eliminate_zeros()
    col = np.repeat(np.arange(A.shape[1]), np.diff(A.indptr))
    row = A.indices
    new = np.ones(row.size, bool)
    new[1:] = (np.diff(row) != 1) | (np.diff(col) != 0)
    starts = np.flatnonzero(new)
    lengths = np.diff(np.append(starts, row.size))
    return A, col[starts], starts, row[starts], lengths


def write_bigmat(path, matrices: dict) -> Path:
    """Write ``{name: (matrix, form)}`` or ``{name: matrix}`` (real) as OP4 bigmat binary."""
    path = Path(path)
    with open(path, "wb") as fh:
        for name, item in matrices.items():
            A, form = item if isinstance(item, tuple) else (item, 6 if _symmetric(item) else (1 if item.shape[0] == item.shape[1] else 2))
            A = sp.csc_matrix(A, dtype=float)
            nrow, ncol = A.shape
            head = np.zeros(8, "<i4")
            head[[0, 1, 2, 3, 4, 7]] = [24, ncol, -nrow, form, 2, 24]
            head[5:7] = np.frombuffer(f"{name.upper():<8}"[:8].encode(), "<i4")
            fh.write(head.tobytes())
            A, scol, sdat, srow, slen = _runs(A)
            cols = np.unique(scol)
            # per string: 2 header words + 2 words per value; per column: 4 header + trailer
            s_words = 2 + 2 * slen
            c_first = np.searchsorted(scol, cols)
            nwords = np.add.reduceat(s_words, c_first) if cols.size else np.zeros(0, int)
            c_words = 5 + nwords
            c_off = np.concatenate([[0], np.cumsum(c_words)[:-1]]) if cols.size else np.zeros(0, int)
            buf = np.zeros(int(c_words.sum()), "<i4")
            reclen = (3 + nwords) * 4
            buf[c_off] = reclen
            buf[c_off + 1] = cols + 1
            buf[c_off + 2] = 0
            buf[c_off + 3] = nwords
            buf[c_off + c_words - 1] = reclen
            # string offsets: column offset + 4 + cumulative words of the previous strings of the column
            cum = np.cumsum(s_words) - s_words
            s_col = np.searchsorted(cols, scol)
            s_off = c_off[s_col] + 4 + cum - cum[c_first][s_col]
            buf[s_off] = 2 * slen + 1
            buf[s_off + 1] = srow + 1
            # values: value k of string s at word s_off + 2 + 2k (two words each)
            v_string = np.repeat(np.arange(slen.size), slen)
            k = np.arange(A.data.size) - np.repeat(sdat, slen)
            pos = s_off[v_string] + 2 + 2 * k
            words = A.data.astype("<f8").view("<i4").reshape(-1, 2)
            buf[pos] = words[:, 0]
            buf[pos + 1] = words[:, 1]
            fh.write(buf.tobytes())
            end = np.zeros(7, "<i4")
            end[:4] = [20, ncol + 1, 1, 2]
            end[4:6] = np.array([_END], "<f8").view("<i4")
            end[6] = 20
            fh.write(end.tobytes())
    return path


def _symmetric(A) -> bool:
    A = sp.csr_matrix(A)
    return A.shape[0] == A.shape[1] and abs(A - A.T).max() == 0 if A.nnz else True


def _read_bigmat(raw: np.ndarray, pos: int):
    """Parse one bigmat matrix starting at word ``pos``; returns (name, csc, next pos) or None."""
    w = raw
    if w[pos] != 24:
        return None
    ncol, nrow, form, mtype = (int(x) for x in w[pos + 1:pos + 5])
    if nrow >= 0 or mtype != 2 or w[pos + 7] != 24:
        return None
    name = w[pos + 5:pos + 7].tobytes().decode(errors="replace").strip().lower()
    nrow = -nrow
    p = pos + 8
    starts, stops, ccol = [], [], []
    buf = memoryview(w).cast("B")
    unpack = struct.Struct("<4i").unpack_from
    while True:                                         # one Python step per column record
        reclen, c, _, nwords = unpack(buf, 4 * p)
        if c > ncol:                                    # closing record
            p += 2 + reclen // 4
            break
        starts.append(p + 4)
        stops.append(p + 4 + nwords)
        ccol.append(c - 1)
        p += 5 + nwords
    # the strings of all columns at once: every column advances by one string per pass
    q = np.asarray(starts, np.int64)
    stop = np.asarray(stops, np.int64)
    col = np.asarray(ccol, np.int64)
    parts_pos, parts_col = [], []
    active = np.flatnonzero(q < stop)
    while active.size:
        qa = q[active]
        parts_pos.append(qa)
        parts_col.append(col[active])
        q[active] = qa + 1 + w[qa].astype(np.int64)     # header (L+1) and row, then L words
        active = active[q[active] < stop[active]]
    s_pos = np.concatenate(parts_pos) if parts_pos else np.zeros(0, np.int64)
    s_col = np.concatenate(parts_col) if parts_col else np.zeros(0, np.int64)
    s_len = (w[s_pos].astype(np.int64) - 1) // 2
    rows0 = w[s_pos + 1].astype(np.int64) - 1
    rep = np.repeat(np.arange(s_len.size), s_len)
    k = np.arange(int(s_len.sum())) - np.repeat(np.cumsum(s_len) - s_len, s_len)
    at = s_pos[rep] + 2 + 2 * k
    vals = np.empty((at.size, 2), "<i4")
    vals[:, 0] = w[at]
    vals[:, 1] = w[at + 1]
    data = vals.view("<f8").ravel()
    A = sp.csc_matrix((data, (rows0[rep] + k, s_col[rep])), shape=(nrow, ncol))
    return name, form, A, p


def read(path, names=None) -> dict:
    """``{name (lower case): CSR matrix}`` of an OP4 file: this module's fast path for bigmat
    binary real double (4-byte LE integers), pyyeti's ``op4.read(sparse=None)`` otherwise."""
    path = Path(path)
    raw = np.fromfile(path, dtype="<i4")
    out, pos = {}, 0
    try:
        while pos < raw.size:
            got = _read_bigmat(raw, pos)
            if got is None:
                out = None
                break
            name, _form, A, pos = got
            if names is None or name in names:
                out[name] = A.tocsr()
    except (IndexError, ValueError):
        out = None
    if out is None:
        from ._pyyeti import nastran
        _, _, op4 = nastran()
        mats = op4.read(str(path), sparse=None)        # dense layouts read dense (vectorised), bigmat sparse
        out = {k: sp.csr_matrix(v) for k, v in mats.items() if names is None or k in names}
    return out
