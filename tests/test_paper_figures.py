"""`masv figures`: the paper's Figs. 5-7 written as PNG files; bad input refused before any work."""
import pytest

from verification.cli import main


def test_figures_refuses_a_simplex_case(capsys):
    assert main(["figures", "--case", "rs25-simplex", "--out", "unused"]) == 2
    assert "FEM case" in capsys.readouterr().err


def test_figures_refuses_a_file_as_out(tmp_path, capsys):
    p = tmp_path / "a-file"
    p.write_text("x")
    assert main(["figures", "--case", "single-engine", "--out", str(p)]) == 2
    assert "--out" in capsys.readouterr().err
    assert p.read_text() == "x"


def test_figures_refuses_two_cases(capsys):
    assert main(["figures", "--case", "single-engine", "--case", "single-engine"]) == 2


@pytest.mark.filterwarnings("ignore")
def test_figures_write_three_pngs_and_keep_other_files(tmp_path):
    """Single engine, --quick: three PNG files beside a file of the user's, which stays;
    valid PNG signatures, no temporaries left."""
    keep = tmp_path / "notes.txt"
    keep.write_text("mine")
    assert main(["figures", "--case", "single-engine", "--quick", "--out", str(tmp_path)]) == 0
    pngs = sorted(p.name for p in tmp_path.glob("*.png"))
    assert pngs == ["single-engine-quick-paper_fig5_loop_break.png", "single-engine-quick-paper_fig6_load_stiffness.png",
                    "single-engine-quick-paper_fig7_piston.png"]
    for p in tmp_path.glob("*.png"):
        assert p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert keep.read_text() == "mine"
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]      # no temporaries left
