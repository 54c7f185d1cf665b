"""Publishing the report directory: user files are never deleted, output paths are checked
before any work, the publication is one atomic step that survives SIGINT/SIGTERM/SIGKILL at every
stage, and concurrent runs into one --out both end cleanly with one complete report."""
from __future__ import annotations

import concurrent.futures
import json
import os
import signal
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest
from matplotlib.figure import Figure

from masv.validation import ValidationError
from verification.checks import CaseResult, relative_check
from verification.cli import main
from verification.report import MARKER, preflight, validate_results_json, write_report
from verification.report.publish import STAGES, exchange, inspect_out

ROOT = Path(__file__).resolve().parents[1]
PNG = b"\x89PNG\r\n\x1a\n"


def _result(name="case A", n_fig=2):
    r = CaseResult(name, checks=[relative_check("V2", "f_p", "Hz", 7.8, "Eq. 9", 7.8, "MASV", 1e-3)])
    for k in range(n_fig):
        fig = Figure(figsize=(2, 1.5))
        fig.add_subplot().plot([0, 1], [0, k])
        r.add_figure(f"fig{k}", fig, "V2")
    return r


def _user_dir(d: Path) -> dict:
    (d / "sub").mkdir(parents=True)
    (d / "thesis.tex").write_text("\\documentclass{article}")
    (d / "sub" / "data.csv").write_text("1,2,3\n")
    return _snapshot(d)


def _snapshot(d: Path) -> dict:
    return {str(p.relative_to(d)): (p.read_bytes() if p.is_file() else None) for p in sorted(d.rglob("*"))}


def _complete(d: Path) -> str:
    """Assert ``d`` holds a complete report; return its command (which run wrote it)."""
    marker = json.loads((d / MARKER).read_text())
    assert marker["tool"] == "masv-xverify" and marker["owns_directory"] is True
    for rel in marker["files"]:
        data = (d / rel).read_bytes()
        if rel.endswith(".png"):
            assert data.startswith(PNG), rel
    assert set(marker["files"]) >= {"results.json", "report.html", "report.txt"}
    assert (d / "report.html").read_text().rstrip().endswith("</html>")
    doc = json.loads((d / "results.json").read_text())
    validate_results_json(doc)
    for case in doc["cases"]:
        for rel in case["figures"]:
            assert (d / rel).read_bytes().startswith(PNG)
    return doc["command"]


def _temporaries(parent: Path) -> list[str]:
    return sorted(n for n in os.listdir(parent) if ".masv-tmp." in n or ".masv-old." in n)


# ----------------------------------------------------------------------------- user files

def test_out_on_a_directory_of_user_files_is_refused_before_any_work(tmp_path, monkeypatch, capsys):
    d = tmp_path / "thesis"
    before = _user_dir(d)
    import verification.runner as runner

    monkeypatch.setattr(runner, "run_case", lambda *a, **k: pytest.fail("ran a case before refusing --out"))
    assert main(["verify", "--case", "rs25-simplex", "--out", str(d)]) == 2
    err = capsys.readouterr().err
    assert "--out" in err and "did not write" in err and "--force" in err
    assert _snapshot(d) == before
    assert sorted(os.listdir(tmp_path)) == ["thesis"]


def test_out_dot_in_the_working_directory_is_refused(tmp_path, monkeypatch, capsys):
    before = _user_dir(tmp_path)
    monkeypatch.chdir(tmp_path)
    import verification.runner as runner

    monkeypatch.setattr(runner, "run_case", lambda *a, **k: pytest.fail("ran a case before refusing --out"))
    assert main(["verify", "--case", "rs25-simplex", "--out", "."]) == 2
    assert "--out" in capsys.readouterr().err
    assert _snapshot(tmp_path) == before


def test_force_writes_beside_user_files_and_keeps_them(tmp_path, capsys):
    d = tmp_path / "thesis"
    before = _user_dir(d)
    assert main(["verify", "--case", "rs25-simplex", "--out", str(d), "--force"]) == 0
    after = _snapshot(d)
    assert all(after[k] == v for k, v in before.items())                # every user file unchanged
    assert _complete_merged(d) == "masv verify --case rs25-simplex --out " + str(d) + " --force"
    assert sorted(os.listdir(tmp_path)) == ["thesis"]          # nothing written beside the user's folder
    # a merged directory is merged again (never swapped): the user's files stay
    write_report([_result()], d, command="again", settings={})
    after = _snapshot(d)
    assert all(after[k] == v for k, v in before.items())
    assert json.loads((d / "results.json").read_text())["command"] == "again"


def _complete_merged(d: Path) -> str:
    marker = json.loads((d / MARKER).read_text())
    assert marker["owns_directory"] is False
    assert all((d / f).is_file() for f in marker["files"])
    doc = json.loads((d / "results.json").read_text())
    validate_results_json(doc)
    return doc["command"]


def test_force_never_overwrites_a_file_it_did_not_write(tmp_path):
    d = tmp_path / "mine"
    d.mkdir()
    (d / "report.html").write_text("my own page")
    with pytest.raises(ValidationError, match=r"^--out: .*report.html exists and was not written by masv"):
        write_report([_result()], d, command="c", settings={}, force=True)
    assert (d / "report.html").read_text() == "my own page"
    assert sorted(os.listdir(d)) == ["report.html"]


def test_a_report_that_now_holds_a_user_file_is_not_replaced(tmp_path):
    d = tmp_path / "rep"
    write_report([_result()], d, command="first", settings={})
    (d / "notes.txt").write_text("keep me")
    with pytest.raises(ValidationError, match=r"^--out: .*files masv did not write \(notes.txt\)"):
        preflight(d, None, False)
    assert inspect_out(d, force=True) == "merge"
    write_report([_result()], d, command="second", settings={}, force=True)
    assert (d / "notes.txt").read_text() == "keep me"


def test_empty_and_missing_directories_are_fine(tmp_path):
    assert preflight(tmp_path / "new" / "deeper", None, False) == "new"
    (tmp_path / "empty").mkdir()
    assert preflight(tmp_path / "empty", None, False) == "replace"
    write_report([_result()], tmp_path / "empty", command="c", settings={})
    assert _complete(tmp_path / "empty") == "c"


# ----------------------------------------------------------------------------- output paths

@pytest.mark.parametrize("what", ["out-is-file", "out-parent-is-file", "json-is-dir", "json-under-file",
                                  "json-inside-out"])
def test_bad_output_paths_exit_2_before_any_work(tmp_path, monkeypatch, capsys, what):
    f = tmp_path / "afile"
    f.write_text("x")
    out, js = tmp_path / "rep", None
    if what == "out-is-file":
        out = f
    elif what == "out-parent-is-file":
        out = f / "rep"
    elif what == "json-is-dir":
        js = tmp_path
    elif what == "json-under-file":
        js = f / "r.json"
    else:
        js = out / "r.json"
    import verification.runner as runner

    monkeypatch.setattr(runner, "run_case", lambda *a, **k: pytest.fail("ran a case before checking paths"))
    argv = ["verify", "--case", "rs25-simplex", "--out", str(out)] + (["--json", str(js)] if js else [])
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert ("--json" if js else "--out") in err
    assert sorted(os.listdir(tmp_path)) == ["afile"]
    assert f.read_text() == "x"


@pytest.mark.skipif(os.geteuid() == 0, reason="root can write anywhere")
def test_unwritable_json_folder_is_refused(tmp_path):
    ro = tmp_path / "ro"
    ro.mkdir()
    ro.chmod(0o500)
    try:
        with pytest.raises(ValidationError, match=r"^--json: .*not writable"):
            preflight(tmp_path / "rep", ro / "r.json", False)
    finally:
        ro.chmod(0o700)


def test_exchange_swaps_two_directories(tmp_path):
    a, b = tmp_path / "a", tmp_path / "b"
    a.mkdir()
    b.mkdir()
    (a / "x").write_text("a")
    (b / "x").write_text("b")
    if not exchange(a, b):
        pytest.skip("renameat2(RENAME_EXCHANGE) is not available here (the fallback is tested below)")
    assert (a / "x").read_text() == "b" and (b / "x").read_text() == "a"


# ----------------------------------------------------------------------------- kills

# A publishing run in a subprocess, light to start (no matplotlib: the figures are tiny real PNGs).
_DRIVER = textwrap.dedent("""
    import struct, sys, zlib
    from verification.checks import CaseResult, relative_check
    from verification.report import write_report

    def chunk(kind, data):
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data))

    class Png:
        def __init__(self, k):
            raw = b"".join(b"\\x00" + bytes([40 * k, 80, 160]) * 4 for _ in range(3))
            self.data = (b"\\x89PNG\\r\\n\\x1a\\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", 4, 3, 8, 2, 0, 0, 0))
                         + chunk(b"IDAT", zlib.compress(raw)) + chunk(b"IEND", b""))
        def savefig(self, f, **kw):
            f.write(self.data)

    r = CaseResult("case A", checks=[relative_check("V2", "f_p", "Hz", 7.8, "Eq. 9", 7.8, "MASV", 1e-3)])
    for k in range(3):
        r.add_figure(f"fig{k}", Png(k), "V2")
    if len(sys.argv) > 4:                     # a SIGTERM handler as the CLI would install one
        import os, signal
        from verification.report import cleanup_temporaries
        def handler(signum, frame):
            if sys.argv[4] == "raise":
                raise SystemExit(143)
            cleanup_temporaries()
            os._exit(143)
        signal.signal(signal.SIGTERM, handler)
    write_report([r], sys.argv[1], command=sys.argv[2], settings={}, json_path=sys.argv[3])
""")


def _env(**extra):
    env = dict(os.environ, PYTHONPATH=str(ROOT), MPLBACKEND="Agg")
    env.update(extra)
    return env


def _killed_run(tmp: Path, stage: str, sig: str, fallback: bool, handler: str = ""):
    out = tmp / "rep"
    write_report([_result()], out, command="old", settings={})
    env = _env(MASV_TEST_STOP_AT=stage, MASV_TEST_STOP_SIGNAL=sig, **({"MASV_TEST_NO_EXCHANGE": "1"} if fallback else {}))
    p = subprocess.run([sys.executable, "-c", _DRIVER, str(out), "new", str(tmp / "r.json")] + ([handler] if handler else []),
                       env=env, capture_output=True, text=True, timeout=60)
    return out, p


_KILLS = [(st, sig, False) for st in STAGES if st != "old-moved-aside" for sig in ("INT", "TERM", "KILL")]
_KILLS += [(st, sig, True) for st in ("marker-written", "old-moved-aside", "exchanged") for sig in ("INT", "TERM", "KILL")]


@pytest.mark.slow
def test_kill_at_every_stage_leaves_old_or_new_report(tmp_path):
    """SIGINT, SIGTERM and SIGKILL at every stage of publishing (with renameat2 and with the
    two-rename fallback): afterwards the old or the new report is complete under --out (the
    fallback killed between its renames is repaired by the next run), and after the next run no
    temporary is left."""
    def one(k):
        stage, sig, fallback = _KILLS[k]
        tmp = tmp_path / f"{k:02d}-{stage}-{sig}{'-fallback' if fallback else ''}"
        tmp.mkdir()
        return tmp, _killed_run(tmp, stage, sig, fallback)

    with concurrent.futures.ThreadPoolExecutor(max_workers=3) as pool:
        runs = list(pool.map(one, range(len(_KILLS))))
    for (stage, sig, fallback), (tmp, (out, p)) in zip(_KILLS, runs):
        label = f"{stage}/{sig}{'/fallback' if fallback else ''}"
        expected_rc = {"INT": (-signal.SIGINT, 1, 130), "TERM": (-signal.SIGTERM,), "KILL": (-signal.SIGKILL,)}[sig]
        assert p.returncode in expected_rc, (label, p.returncode, p.stderr[-2000:])
        if not (fallback and stage == "old-moved-aside" and sig != "INT"):
            cmd = _complete(out)
            after = STAGES.index(stage) >= STAGES.index("exchanged")
            assert cmd == ("new" if after else "old"), label
        if sig == "INT":                      # KeyboardInterrupt: the publisher cleans up itself
            assert _temporaries(tmp) == [], label
        write_report([_result("next")], out, command="next", settings={})
        assert _complete(out) == "next", label
        assert _temporaries(tmp) == [], label
        assert sorted(n for n in os.listdir(tmp) if n != "r.json") == ["rep"], label


def _cli(out: Path, **env):
    return subprocess.Popen([sys.executable, "-m", "verification.cli", "verify", "--case", "rs25-simplex",
                             "--out", str(out)], env=_env(**env), cwd=ROOT, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)


@pytest.mark.slow
@pytest.mark.parametrize("stage, sig", [("figures-written", "INT"), ("marker-written", "TERM"),
                                        ("exchanged", "KILL")])
def test_cli_killed_while_publishing(tmp_path, stage, sig):
    out = tmp_path / "rep"
    write_report([_result()], out, command="old", settings={})
    p = _cli(out, MASV_TEST_STOP_AT=stage, MASV_TEST_STOP_SIGNAL=sig)
    p.communicate(timeout=120)
    assert p.returncode != 0
    cmd = _complete(out)
    assert (cmd == "old") == (STAGES.index(stage) < STAGES.index("exchanged"))
    assert cmd in ("old", f"masv verify --case rs25-simplex --out {out}")
    write_report([_result()], out, command="next", settings={})
    assert _temporaries(tmp_path) == []


@pytest.mark.slow
def test_two_concurrent_runs_into_one_out(tmp_path):
    """Both end with exit 0; the second waits for the first's lock (and says so); one complete
    report remains, no temporary."""
    out = tmp_path / "rep"
    procs = [_cli(out, MASV_TEST_STOP_AT="locked", MASV_TEST_STOP_SIGNAL="SLEEP", MASV_TEST_SLEEP="4")
             for _ in range(2)]
    outs = [p.communicate(timeout=180) for p in procs]
    assert [p.returncode for p in procs] == [0, 0], [e[-1500:] for _, e in outs]
    assert any("waiting for it to finish" in e for _, e in outs)
    assert _complete(out).startswith("masv verify --case rs25-simplex")
    assert _temporaries(tmp_path) == []
    assert sorted(os.listdir(tmp_path)) == ["rep"]


@pytest.mark.parametrize("handler", ["raise", "exit"])
@pytest.mark.parametrize("stage", ["files-written", "old-moved-aside"])
def test_sigterm_handler_leaves_no_temporary(tmp_path, handler, stage):
    """A SIGTERM handler that raises SystemExit, or one that calls cleanup_temporaries() and exits,
    leaves the old report complete and no temporary, without waiting for the next run."""
    out, p = _killed_run(tmp_path, stage, "TERM", fallback=stage == "old-moved-aside", handler=handler)
    assert p.returncode == 143, p.stderr[-2000:]
    assert _complete(out) == "old"
    assert _temporaries(tmp_path) == []


def test_previous_version_leftovers_are_repaired_and_removed(tmp_path):
    """The previous version's swap, killed between its renames, left the report hidden as
    ``.rep.old-*`` and no ``rep``: the next run puts it back before replacing it, and removes the
    ``.rep.*.tmp`` build directories and the lock file ``.rep.masv-lock`` earlier versions left."""
    hidden = tmp_path / ".rep.old-0123456789ab"
    write_report([_result()], hidden, command="old", settings={})
    (tmp_path / ".rep.abcd.tmp" / "case").mkdir(parents=True)
    (tmp_path / ".rep.abcd.tmp" / "case" / "x.png").write_bytes(PNG)
    (tmp_path / ".rep.masv-lock").write_text("12345\n")     # the lock file an earlier version left
    from verification.report.publish import _remove_stale

    _remove_stale(tmp_path / "rep")
    assert _complete(tmp_path / "rep") == "old"
    assert sorted(os.listdir(tmp_path)) == ["rep"]
    write_report([_result()], tmp_path / "rep", command="new", settings={})
    assert _complete(tmp_path / "rep") == "new"
