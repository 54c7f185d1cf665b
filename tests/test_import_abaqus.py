"""Abaqus input-file parsing (*NODE, *ELEMENT continuation lines, *NSET/*ELSET with GENERATE,
*NSET from an element set, keywords in any case) and both matrix export formats; Exudyn's own
ImportFromAbaqusInputFile as an independent reader of the same nodes and elements."""
import numpy as np
import pytest
import scipy.sparse as sp

from fem_models.io.abaqus import read_input, read_matrix
from masv.validation import ValidationError

# one C3D10 tetrahedron (corners 1-4 at the unit simplex, mid nodes 5-10) and one C3D4 on top
INP = """*Heading
** two tetrahedra
*Part, name=Part-1
*Node
 1, 0., 0., 0.
 2, 1., 0., 0.
 3, 0., 1., 0.
 4, 0., 0., 1.
 5, 0.5, 0., 0.
 6, 0.5, 0.5, 0.
 7, 0., 0.5, 0.
 8, 0., 0., 0.5
 9, 0.5, 0., 0.5
10, 0., 0.5, 0.5
*Element, type=C3D10, elset=QUAD
1, 1, 2, 3, 4, 5, 6, 7, 8,
9, 10
*element, TYPE=c3d4
2, 2, 3, 4, 1
*Nset, nset=BASE, generate
 1, 3, 1
*NSET, NSET=MIDS
5, 6, 7
8, 9, 10
*Elset, elset=ALL, generate
1, 2, 1
*Nset, nset=QNODES, elset=QUAD
*Material, name=STEEL
*Elastic
2.0e11, 0.3
*Density
7850.
*End Part
"""


@pytest.fixture()
def inp(tmp_path):
    p = tmp_path / "two.inp"
    p.write_text(INP)
    return p


def test_input_file(inp):
    m = read_input(inp)
    assert m.ids.tolist() == list(range(1, 11))
    assert m.elements["Tet10"].tolist() == [[1, 2, 3, 4, 5, 6, 7, 8, 9, 10]]
    assert m.elements["Tet4"].tolist() == [[2, 3, 4, 1]]
    assert m.nsets["BASE"].tolist() == [1, 2, 3]                    # GENERATE 1..3
    assert m.nsets["MIDS"].tolist() == [5, 6, 7, 8, 9, 10]
    assert m.elsets["ALL"].tolist() == [1, 2] and m.elsets["QUAD"].tolist() == [1]
    assert m.nsets["QNODES"].tolist() == list(range(1, 11))         # nodes of element set QUAD
    assert m.material == (2.0e11, 0.3, 7850.0)
    assert m.xyz[5].tolist() == [0.5, 0.5, 0.0]


def test_exudyn_reads_the_same_mesh(tmp_path):
    """Exudyn's reader (one *Part, one element block, labels 1..n) on the C3D10 part alone."""
    from exudyn.FEM import FEMinterface
    text = INP.split("*element, TYPE=c3d4")[0]
    p = tmp_path / "one.inp"
    p.write_text(text)
    fem = FEMinterface()
    nodes = fem.ImportFromAbaqusInputFile(str(p), typeName="Part", name="Part-1", createSurfaceTrigs=False)
    m = read_input(p)
    assert np.array_equal(nodes, m.xyz)
    assert np.array_equal(fem.elements[0]["Tet10"], m.elements["Tet10"] - 1)


def test_matrix_formats(tmp_path):
    ids = np.array([10, 20])                                        # labels not 1..n
    A = np.arange(1.0, 37.0).reshape(6, 6)
    A = A + A.T
    lower = sp.tril(sp.csr_matrix(A)).tocoo()
    # FORMAT=COORDINATE: row column value, lower triangle (read by Exudyn's reader)
    np.savetxt(tmp_path / "c.mtx", np.column_stack([lower.row + 1, lower.col + 1, lower.data]), fmt=["%d", "%d", "%.17e"])
    assert np.array_equal(read_matrix(tmp_path / "c.mtx", "stiffness", ids).toarray(), A)
    # FORMAT=MATRIX INPUT: node, dof, node, dof, value (labels)
    rows = [f"{ids[r // 3]},{r % 3 + 1}, {ids[c // 3]},{c % 3 + 1}, {float(v)!r}" for r, c, v in zip(lower.row, lower.col, lower.data)]
    (tmp_path / "m.mtx").write_text("\n".join(rows) + "\n")
    assert np.array_equal(read_matrix(tmp_path / "m.mtx", "mass", ids).toarray(), A)
    (tmp_path / "bad.mtx").write_text("10,4, 10,4, 1.0\n")
    with pytest.raises(ValidationError, match=r"model.mass: .*DoF numbers \[4\] found; only translations 1-3"):
        read_matrix(tmp_path / "bad.mtx", "mass", ids)
    (tmp_path / "big.mtx").write_text("1 1 1.0\n7 7 1.0\n")
    with pytest.raises(ValidationError, match=r"DoF map does not match the matrices: big.mtx has equation 7"):
        read_matrix(tmp_path / "big.mtx", "stiffness", ids)


def test_two_parts_refused(tmp_path):
    p = tmp_path / "x.inp"
    p.write_text(INP + "*Part, name=Part-2\n")
    with pytest.raises(ValidationError, match=r"x.inp:\d+: more than one \*PART"):
        read_input(p)
