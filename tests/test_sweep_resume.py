"""An interrupted sweep resumes from its completed samples: the store of parts, and `masv sweep`
killed (SIGKILL, no clean-up) mid-run and run again gives the table of an uninterrupted run."""
from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from verification.sweep.checkpoint import Checkpoint

ROOT = Path(__file__).resolve().parents[1]
SPEC = """[sweep]
samples = 48
seed = 3
verify_worst = 0
[[parameter]]
name = "actuator.K_ac"
distribution = "uniform"
low = 0.5
high = 1.5
relative = true
"""


def _part(idx, n_cols=3):
    idx = np.asarray(idx)
    return idx, np.outer(idx, np.arange(1.0, n_cols + 1)), [f"e{i}" if i % 2 else "" for i in idx], (0.5, 0.25)


def test_parts_are_kept_and_read_back_each_sample_once(tmp_path):
    c = Checkpoint("ab" * 32, root=tmp_path)
    c.add(_part([0, 1, 2]))
    c.add(_part([5, 6]))
    c.add(_part([2, 3]))                              # overlaps a stored part: not taken twice
    (c.dir / "part-000000009-1-9.npz").write_bytes(b"PK\x03\x04 truncated")   # unreadable: ignored
    parts = c.load(n=10, n_cols=3)
    got = sorted(i for p in parts for i in p[0].tolist())
    assert got == [0, 1, 2, 5, 6]
    p = next(p for p in parts if 5 in p[0])
    assert p[1].tolist() == [[5.0, 10.0, 15.0], [6.0, 12.0, 18.0]] and p[2] == ["e5", ""] and p[3] == (0.5, 0.25)
    assert c.load(n=6, n_cols=3) and all(p[0].max() < 6 for p in c.load(n=6, n_cols=3))   # out of range: skipped
    assert c.load(n=10, n_cols=4) == []               # other columns: another sweep's parts
    c.remove()
    assert not c.dir.exists()


def _sweep(tmp_path: Path, out: str, **env):
    e = dict(os.environ, PYTHONPATH=str(ROOT), XDG_CACHE_HOME=str(tmp_path / "cache"), MPLBACKEND="Agg", **env)
    return subprocess.run([sys.executable, "-m", "verification.cli", "sweep", "--case", "rs25-simplex", "--spec",
                           str(tmp_path / "spec.toml"), "--out", str(tmp_path / out), "--workers", "1"],
                          env=e, cwd=tmp_path, capture_output=True, text=True, timeout=300)


@pytest.mark.slow
def test_a_killed_sweep_resumes_with_the_same_table(tmp_path):
    import pandas as pd

    (tmp_path / "spec.toml").write_text(SPEC)
    killed = _sweep(tmp_path, "resumed", MASV_TEST_SWEEP_STOP_AFTER="4")
    assert killed.returncode == -9, killed.stderr[-2000:]
    assert not (tmp_path / "resumed").exists()
    parts = list((tmp_path / "cache" / "masv" / "sweeps").glob("*/part-*.npz"))
    assert len(parts) == 4
    again = _sweep(tmp_path, "resumed")
    assert again.returncode == 0, again.stderr[-2000:]
    kept = 48 * 4 // 24                               # 24 batches of 2 samples on one worker
    assert f"resuming: {kept} of 48 samples" in again.stderr
    assert not list((tmp_path / "cache" / "masv" / "sweeps").glob("*/part-*"))    # removed once published
    whole = _sweep(tmp_path, "whole")
    assert whole.returncode == 0 and "resuming" not in whole.stderr
    a, b = pd.read_csv(tmp_path / "resumed" / "sweep.csv"), pd.read_csv(tmp_path / "whole" / "sweep.csv")
    pd.testing.assert_frame_equal(a, b, check_exact=True)
    assert len(a) == 48 and a["sample"].tolist() == list(range(48))
