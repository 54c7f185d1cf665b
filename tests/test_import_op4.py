"""The vectorised OP4 bigmat reader/writer against pyyeti's (the reference implementation)."""
from pathlib import Path

import numpy as np
import pytest
import scipy.sparse as sp

from fem_models.io import op4 as fast
from fem_models.io._pyyeti import nastran

pyyeti_op4 = nastran()[2]
DATA = Path(__file__).resolve().parent / "data"


def _pair():
    A = sp.random(300, 300, density=0.05, random_state=1, format="csr")
    A = (A + A.T + sp.eye(300)).tocsr()
    B = sp.random(300, 200, density=0.05, random_state=2, format="csr")
    B[5, :] = 0.0                                  # empty row, columns without data, long strings
    B[:, 7] = np.arange(300)[:, None] + 1.0
    return A, sp.csr_matrix(B)


def test_same_bytes_as_pyyeti(tmp_path):
    A, B = _pair()
    pyyeti_op4.write(str(tmp_path / "p.op4"), {"KGG": (A, 6), "PX": (B, 2)}, sparse="bigmat")
    fast.write_bigmat(tmp_path / "f.op4", {"KGG": (A, 6), "PX": (B, 2)})
    assert (tmp_path / "p.op4").read_bytes() == (tmp_path / "f.op4").read_bytes()


def test_read_agrees_with_pyyeti(tmp_path):
    A, B = _pair()
    pyyeti_op4.write(str(tmp_path / "p.op4"), {"KGG": (A, 6), "PX": (B, 2)}, sparse="bigmat")
    got = fast.read(tmp_path / "p.op4")
    ref = pyyeti_op4.read(str(tmp_path / "p.op4"), sparse=True)
    assert sorted(got) == sorted(ref) == ["kgg", "px"]
    for k in got:
        assert abs(got[k] - sp.csr_matrix(ref[k])).max() == 0.0
    assert abs(got["kgg"] - A).max() == 0.0 and abs(got["px"] - B).max() == 0.0


def test_other_layouts_go_to_pyyeti():
    """inboard.op4 (written by Nastran): whatever its layout, the result equals pyyeti's."""
    got = fast.read(DATA / "inboard.op4")
    ref = pyyeti_op4.read(str(DATA / "inboard.op4"), sparse=True)
    assert sorted(got) == sorted(ref)
    for k in got:
        assert abs(got[k] - sp.csr_matrix(ref[k])).max() == 0.0


def test_pyyeti_leaves_numpy_print_options_alone():
    """pyyeti's n2p sets numpy's legacy printing on import; the project's import restores it."""
    before = np.get_printoptions()
    nastran()
    assert np.get_printoptions() == before
