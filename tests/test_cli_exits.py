"""How the command line ends: one line and exit 130/143 on SIGINT/SIGTERM, exit 3 with
the traceback in a log file on an internal error, exit 2 (and the earlier report untouched) when
bad input is found only inside a case.  Never a traceback on the terminal."""
from __future__ import annotations

import hashlib
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from masv.validation import ValidationError
from verification import cli

ROOT = Path(__file__).resolve().parents[1]


def _snapshot(d: Path) -> dict:
    return {str(p.relative_to(d)): hashlib.sha256(p.read_bytes()).hexdigest() for p in sorted(d.rglob("*")) if p.is_file()}


@pytest.mark.slow
@pytest.mark.parametrize("sig,code,word", [(signal.SIGINT, 130, "interrupted"), (signal.SIGTERM, 143, "terminated")])
def test_signal_ends_with_one_line(sig, code, word, tmp_path):
    out = tmp_path / "report"
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    p = subprocess.Popen([sys.executable, "-m", "verification.cli", "verify", "--case", "single-engine", "--quick",
                          "--out", str(out)], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env,
                         cwd=tmp_path)
    seen = []
    t0 = time.time()
    while time.time() - t0 < 120:                    # wait until the run is inside its work
        line = p.stderr.readline()
        seen.append(line)
        if "FEM modes" in line or not line:
            break
    p.send_signal(sig)
    _, rest = p.communicate(timeout=120)
    err = "".join(seen) + rest
    assert p.returncode == code, err
    assert "Traceback" not in err
    assert err.strip().splitlines()[-1] == f"masv: {word}"
    assert not out.exists()


def test_internal_error_exits_3_with_the_traceback_in_a_log(monkeypatch, capsys, tmp_path):
    import verification.cli as c

    def broken(args):
        raise ZeroDivisionError("injected fault")

    monkeypatch.setattr(c, "cmd_cases", broken)
    monkeypatch.setattr("tempfile.tempdir", str(tmp_path))
    assert cli.main(["cases"]) == 3
    err = capsys.readouterr().err
    assert "internal error" in err and "Traceback" not in err
    log = Path(re.search(r"traceback written to (\S+);", err).group(1))
    assert log.parent == tmp_path
    text = log.read_text()
    assert "Traceback" in text and "ZeroDivisionError: injected fault" in text


def test_bad_input_found_inside_a_case_exits_2_and_keeps_the_earlier_report(monkeypatch, capsys, tmp_path):
    out = tmp_path / "report"
    assert cli.main(["verify", "--case", "rs25-simplex", "--out", str(out)]) == 0
    before = _snapshot(out)
    import verification.suite.simplex as runner      # where the simplex formulations are built

    def late(*a, **k):
        raise ValidationError("simplex.load.K_L", "found late")

    monkeypatch.setattr(runner, "simplex_model", late)
    capsys.readouterr()
    assert cli.main(["verify", "--case", "rs25-simplex", "--out", str(out)]) == 2
    assert "simplex.load.K_L: found late" in capsys.readouterr().err
    assert _snapshot(out) == before


def test_a_model_error_inside_a_case_is_still_a_case_error(monkeypatch, tmp_path):
    """Errors of the models (not of the input) stay findings of the case: exit 1, report written."""
    import verification.suite.simplex as runner      # where the simplex formulations are built

    def fails(*a, **k):
        raise RuntimeError("model failure")

    monkeypatch.setattr(runner, "simplex_model", fails)
    assert cli.main(["verify", "--case", "rs25-simplex", "--out", str(tmp_path / "r")]) == 1
    assert (tmp_path / "r" / "results.json").is_file()
