"""The g-set bulk reader's coordinate systems against hand-computed positions and frames:
spherical CORD2S (CP and CD), CORD1R defined by grids, cylindrical CD evaluated at the grid,
and the RBE2 map's rigid-link rows."""
import numpy as np
import pytest

from fem_models.io.gset import rbe2_map, read_gset_bulk
from masv.validation import ValidationError

DECK = """BEGIN BULK
CORD2S,5,0,1.,2.,3.,1.,2.,4.
,2.,2.,3.
CORD2C,7,0,0.,0.,0.,0.,0.,1.
,1.,0.,0.
CORD1R,6,21,22,23
GRID,11,5,2.,90.,90.,5
GRID,21,,0.,0.,0.
GRID,22,,0.,0.,5.
GRID,23,,0.,3.,0.
GRID,24,6,1.,2.,3.,6
GRID,31,,0.,2.,0.,7
RBE2,40,21,123456,31
ENDDATA
"""


def test_frames_and_positions_by_hand(tmp_path):
    p = tmp_path / "c.bdf"
    p.write_text(DECK)
    b = read_gset_bulk(p)
    pos = {int(g): k for k, g in enumerate(b.ids)}
    # spherical (r, theta, phi) = (2, 90, 90) about (1, 2, 3): basic (1, 4, 3); e_r = y, e_theta = -z, e_phi = -x
    assert b.xyz[pos[11]] == pytest.approx([1.0, 4.0, 3.0], abs=1e-12)
    assert b.T[pos[11]] == pytest.approx(np.array([[0, 1, 0], [0, 0, -1], [-1, 0, 0]]).T, abs=1e-12)
    # CORD1R on grids 21 (origin), 22 (z axis), 23 (x-z plane): x = basic y, y = -x, z = z
    assert b.xyz[pos[24]] == pytest.approx([-2.0, 1.0, 3.0], abs=1e-12)
    assert b.T[pos[24]] == pytest.approx(np.array([[0, 1, 0], [-1, 0, 0], [0, 0, 1]]).T, abs=1e-12)
    # cylindrical CD at theta = 90 deg: e_r = y, e_theta = -x, e_z = z
    assert b.T[pos[31]] == pytest.approx(np.array([[0, 1, 0], [-1, 0, 0], [0, 0, 1]]).T, abs=1e-12)


def test_rbe2_rows_are_the_rigid_link(tmp_path):
    """RBE2 21 -> 31 (arm d = (0, 2, 0)): u_31 = u_21 + theta_21 x d, theta_31 = theta_21."""
    p = tmp_path / "c.bdf"
    p.write_text(DECK)
    b = read_gset_bulk(p)
    G, keep = rbe2_map(b)
    row = {(int(g), int(c)): k for k, (g, c) in enumerate(b.dof)}
    col = {int(k): j for j, k in enumerate(keep)}
    A = G.toarray()
    link = A[[row[(31, c)] for c in range(1, 7)]][:, [col[row[(21, c)]] for c in range(1, 7)]]
    d = np.array([0.0, 2.0, 0.0])
    want = np.eye(6)
    want[:3, 3:] = -np.array([[0, -d[2], d[1]], [d[2], 0, -d[0]], [-d[1], d[0], 0]])
    assert link == pytest.approx(want, abs=1e-15)
    assert not any((31, c) in {tuple(x) for x in b.dof[keep]} for c in range(1, 7))


def test_cord1_on_an_unlocated_grid_is_refused(tmp_path):
    p = tmp_path / "c.bdf"
    p.write_text(DECK.replace("CORD1R,6,21,22,23", "CORD1R,6,21,22,99"))
    with pytest.raises(ValidationError, match=r"CORD1R 6: its grids \[21, 22, 99\]"):
        read_gset_bulk(p)
