"""Bad command lines of every command other than a verification's case file: one table of rows
(argv, expected exit code, a phrase the message must contain).  Each row runs in a folder of the
user's files (a note, a study folder with its own ``sweep.csv``, a folder holding a ``model.bdf``
and ``interface.toml``, a PNG of the user's named like a masv figure, a sweep spec, a version-1
results file) and must end with that exit code within seconds, print the phrase, never a
traceback, and leave every file of the folder byte for byte as it was, with nothing added.

Below the table: the outputs that ARE accepted (a PNG masv wrote may be replaced, repeated
``--config`` runs every case), the lock that leaves no file in the user's folder, and the terminal
summary's width.
"""
from __future__ import annotations

import copy
import hashlib
import json
import os
import socket
import time
from pathlib import Path

import pytest

from verification import cli

SPEC = """[sweep]
samples = 4
[[parameter]]
name = "actuator.K_ac"
distribution = "uniform"
low = 0.9
high = 1.1
relative = true
"""
SE = ["--case", "single-engine"]
RS = ["--case", "rs25-simplex"]
SWEEP = ["sweep", *RS, "--spec", "spec.toml"]
GREEN = ["greenrun", *SE, "--quick"]


def _free_port() -> int:
    """A local TCP port nothing listens on (bound, then released)."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _png_of_the_user(path: Path) -> None:
    from matplotlib.figure import Figure
    fig = Figure(figsize=(1, 1))
    fig.add_subplot().plot([0, 1])
    fig.savefig(path, format="png")                 # no masv mark: a user's file


def _v1_results(path: Path) -> None:
    """A version-1 results.json whose checks lack the error kind (a hand-edited or truncated one)."""
    doc = {"schema": "masv-verify", "version": 1, "created": "2025-01-01T00:00:00Z", "command": "masv verify",
           "settings": {}, "cases": [{"name": "c", "status": "pass", "findings": ["note"], "checks": [
               {"id": "V2", "quantity": "f_p", "unit": "Hz", "reference": {"value": 7.8, "formulation": "Eq. 9"},
                "compared": {"value": 7.8, "formulation": "MASV"}, "error": 0.0, "tolerance": 1e-3,
                "passed": True, "note": ""}]}]}
    path.write_text(json.dumps(doc))


@pytest.fixture
def workspace(tmp_path, monkeypatch):
    w = tmp_path / "work"
    (w / "study").mkdir(parents=True)
    (w / "study" / "sweep.csv").write_text("K_ac,f_L\n1,9.5\n")
    (w / "mine").mkdir()
    (w / "mine" / "model.bdf").write_text("$ my own model\nENDDATA\n")
    (w / "mine" / "interface.toml").write_text("# mine\n")
    (w / "report").mkdir()
    (w / "report" / "report.html").write_text("<html>my page</html>")
    (w / "figs").mkdir()
    _png_of_the_user(w / "figs" / "single-engine-quick-paper_fig5_loop_break.png")
    _png_of_the_user(w / "plot.png")
    (w / "notes.txt").write_text("mine\n")
    (w / "spec.toml").write_text(SPEC)
    (w / "big.toml").write_text(SPEC.replace("samples = 4", "samples = 1_000_000_000"))
    (w / "results-v1.json").parent.mkdir(exist_ok=True)
    _v1_results(w / "results-v1.json")
    (w / "case.toml").write_text((Path(cli.__file__).parent / "cases" / "rs25-simplex.toml").read_text())
    monkeypatch.chdir(w)
    return w


def _snapshot(d: Path) -> dict:
    return {str(p.relative_to(d)): (hashlib.sha256(p.read_bytes()).hexdigest() if p.is_file() else "dir")
            for p in sorted(d.rglob("*"))}


ROWS = [
    # -- the command line itself ---------------------------------------------------------------------
    ("verify-misspelt-option", ["verify", "--quik"], 2, "did you mean '--quick'"),
    ("verify-usage-of-subcommand", ["verify", "--quik"], 2, "usage: masv verify"),
    ("misspelt-command", ["verfy"], 2, "did you mean 'verify'"),
    ("misspelt-case", ["verify", "--case", "rs25-simplx", "--out", "new"], 2, "did you mean 'rs25-simplex'"),
    ("verify-out-twice", ["verify", *RS, "--out", "a", "--out", "b"], 2, "--out: given more than once"),
    # -- verify's outputs --------------------------------------------------------------------------
    ("verify-out-a-file", ["verify", *RS, "--out", "notes.txt"], 2, "not a directory"),
    ("verify-out-under-a-file", ["verify", *RS, "--out", "notes.txt/rep"], 2, "notes.txt is not a directory"),
    ("verify-json-a-folder", ["verify", *RS, "--out", "new", "--json", "study"], 2, "--json"),
    ("verify-json-a-user-file", ["verify", *RS, "--out", "new", "--json", "notes.txt"], 2, "not a masv results.json"),
    ("verify-json-the-input", ["verify", "--config", "case.toml", "--out", "new", "--json", "case.toml"], 2,
     "would replace the input --config"),
    ("verify-force-over-a-user-page", ["verify", *RS, "--out", "report", "--force"], 2,
     "report.html exists and was not written by masv"),
    ("verify-user-dir", ["verify", *RS, "--out", "study"], 2, "masv did not write"),
    # -- sweep -------------------------------------------------------------------------------------
    ("sweep-two-cases", ["sweep", *RS, *SE, "--spec", "spec.toml"], 2, "takes one case, got 2"),
    ("sweep-two-configs", ["sweep", "--config", "case.toml", "--config", "case.toml", "--spec", "spec.toml"], 2,
     "--config: given more than once"),
    ("sweep-samples-huge", [*SWEEP, "--samples", "100000000"], 2, "--samples: 100,000,000 samples"),
    ("sweep-spec-samples-huge", ["sweep", *RS, "--spec", "big.toml"], 2, "sweep.samples"),
    ("sweep-samples-limit-stated", [*SWEEP, "--samples", "100000000"], 2, "the limit is 200,000 rows"),
    ("sweep-scheduler-http", [*SWEEP, "--scheduler", "http://localhost:8786"], 2, "web address"),
    ("sweep-scheduler-bad-port", [*SWEEP, "--scheduler", "tcp://host:notaport"], 2, "port of 'tcp://host:notaport'"),
    ("sweep-scheduler-empty", [*SWEEP, "--scheduler", "tcp://"], 2, "no host"),
    ("sweep-scheduler-no-port", [*SWEEP, "--scheduler", "tcp://localhost"], 2, "no port"),
    ("sweep-scheduler-no-scheme", [*SWEEP, "--scheduler", "localhost:8786"], 2, "--scheduler"),
    ("sweep-scheduler-unreachable", [*SWEEP, "--scheduler", "tcp://127.0.0.1:{port}"], 2, "no Dask scheduler answers"),
    ("sweep-out-user-dir", [*SWEEP, "--out", "study"], 2, "masv did not write"),
    ("sweep-out-force-over-user-csv", [*SWEEP, "--out", "study", "--force"], 2,
     "sweep.csv exists and was not written by masv"),
    ("sweep-out-a-file", [*SWEEP, "--out", "notes.txt"], 2, "not a directory"),
    ("sweep-out-under-a-file", [*SWEEP, "--out", "notes.txt/x"], 2, "notes.txt is not a directory"),
    ("sweep-spec-missing", ["sweep", *RS, "--spec", "nothing.toml"], 2, "--spec: file not found"),
    ("sweep-spec-a-folder", ["sweep", *RS, "--spec", "study"], 2, "is a directory"),
    ("sweep-workers-zero", [*SWEEP, "--workers", "0"], 2, "--workers"),
    ("sweep-negative-samples", [*SWEEP, "--samples", "-4"], 2, "--samples"),
    ("sweep-workers-beyond-memory", [*SWEEP, "--workers", "1000"], 2, "--workers: expected 1 to"),
    ("sweep-workers-with-scheduler", [*SWEEP, "--workers", "2", "--scheduler", "tcp://127.0.0.1:8786"], 2,
     "with --scheduler the running cluster's own workers"),
    # -- export ------------------------------------------------------------------------------------
    ("export-two-cases", ["export", "nastran", *SE, *RS, "-o", "new"], 2, "--case: given more than once"),
    ("export-maxh-tiny", ["export", "nastran", *SE, "-o", "new", "--maxh", "0.002"], 2,
     "--maxh: a mesh size of 0.002 m"),
    ("export-maxh-tiny-bound", ["export", "nastran", *SE, "-o", "new", "--maxh", "0.002"], 2, "expected --maxh >="),
    ("export-maxh-inf", ["export", "nastran", *SE, "-o", "new", "--maxh", "inf"], 2, "--maxh: expected a finite"),
    ("export-maxh-negative", ["export", "abaqus", *SE, "-o", "new", "--maxh", "-1e-1"], 2, "--maxh"),
    ("export-into-user-dir", ["export", "nastran", *SE, "-o", "mine"], 2, "masv did not write"),
    ("export-force-over-user-bdf", ["export", "nastran", *SE, "-o", "mine", "--force"], 2,
     "model.bdf exists and was not written by masv"),
    ("export-force-over-user-interface", ["export", "abaqus", *SE, "-o", "mine", "--force"], 2,
     "interface.toml exists and was not written by masv"),
    ("export-out-a-file", ["export", "nastran", *SE, "-o", "notes.txt"], 2, "not a directory"),
    ("export-simplex", ["export", "nastran", *RS, "-o", "new"], 2, "no FE model"),
    # -- figures and convergence -------------------------------------------------------------------
    ("figures-over-a-user-png", ["figures", *SE, "--quick", "--out", "figs"], 2, "was not written by masv"),
    ("figures-out-a-file", ["figures", *SE, "--out", "notes.txt"], 2, "not a directory"),
    ("figures-two-cases", ["figures", *SE, *SE], 2, "takes one case"),
    ("convergence-out-a-folder", ["convergence", *SE, "--quick", "--out", "study"], 2, "is a directory"),
    ("convergence-out-under-a-file", ["convergence", *SE, "--out", "notes.txt/k.png"], 2, "notes.txt is a file"),
    ("convergence-over-a-user-png", ["convergence", *SE, "--out", "plot.png"], 2, "was not written by masv"),
    ("convergence-not-png", ["convergence", *SE, "--out", "notes.txt"], 2, "expected a .png file name"),
    ("convergence-two-configs", ["convergence", "--config", "case.toml", "--config", "case.toml"], 2,
     "given more than once"),
    # -- baseline ----------------------------------------------------------------------------------
    ("baseline-check-missing-into", ["baseline", "check", *RS, "--into", "missing-dir"], 2,
     "--into: missing-dir is not a directory of stored baselines"),
    ("baseline-update-into-a-file", ["baseline", "update", *RS, "--into", "notes.txt"], 2, "--into"),
    ("baseline-update-under-a-file", ["baseline", "update", *RS, "--into", "notes.txt/b"], 2, "--into"),
    ("baseline-update-without-reason", ["baseline", "update", *RS, "--into", "b"], 2, "--reason: expected the reason"),
    ("baseline-check-with-reason", ["baseline", "check", *RS, "--reason", "x"], 2, "--reason: only"),
    ("baseline-two-configs", ["baseline", "check", "--config", "case.toml", "--config", "case.toml"], 2,
     "given more than once"),
    # -- greenrun (its command-line inputs) --------------------------------------------------------
    ("greenrun-negative-amplitude", [*GREEN, "--amplitudes", "-5e-5", "--out", "new"], 2,
     "--amplitudes: expected positive amplitudes in A"),
    ("greenrun-negative-list", [*GREEN, "--amplitudes", "-5e-5,2e-4", "--out", "new"], 2, "positive amplitudes"),
    ("greenrun-microamps", [*GREEN, "--amplitudes", "50,200,800", "--out", "new"], 2, "looks like microamps"),
    ("greenrun-microamps-range", [*GREEN, "--amplitudes", "50,200,800", "--out", "new"], 2,
     "expected 0 < amplitude <= 0.01 A"),
    ("greenrun-not-numbers", [*GREEN, "--amplitudes", "1e-3,abc", "--out", "new"], 2, "comma-separated numbers"),
    ("greenrun-out-user-dir", [*GREEN, "--out", "study"], 2, "masv did not write"),
    ("greenrun-nonlinear-missing", [*GREEN, "--nonlinear", "none.toml", "--out", "new"], 2,
     "--nonlinear: file not found"),
    ("greenrun-out-twice", [*GREEN, "--out", "a", "--out", "b"], 2, "given more than once"),
    # -- diff --------------------------------------------------------------------------------------
    ("diff-v1-without-error-kind", ["diff", "results-v1.json", "results-v1.json"], 2, "version-1 document"),
    ("diff-a-folder", ["diff", "study", "results-v1.json"], 2, "is a directory"),
    ("diff-not-json", ["diff", "notes.txt", "results-v1.json"], 2, "not a JSON file"),
    # -- the small commands ------------------------------------------------------------------------
    ("modes-two-cases", ["modes", *RS, *SE], 2, "takes one case"),
    ("frf-negative-fmin", ["frf", *RS, "--f-min", "-3"], 2, "--f-min"),
    ("margins-zeta", ["margins", *RS, "--zeta", "2"], 2, "--zeta"),
    ("geometry-two-configs", ["geometry", "--config", "case.toml", "--config", "case.toml"], 2, "given more than once"),
    ("simplex-two-configs", ["simplex", "--config", "case.toml", "--config", "case.toml"], 2, "given more than once"),
    ("simplex-missing-config", ["simplex", "--config", "none.toml"], 2, "none.toml"),
    ("cases-bad-option", ["cases", "--jsn"], 2, "did you mean '--json'"),
]


def test_the_table_covers_every_in_scope_command():
    commands = {r[1][0] for r in ROWS}
    assert commands >= {"verify", "sweep", "export", "figures", "convergence", "baseline", "greenrun", "diff",
                        "modes", "frf", "margins", "geometry", "simplex", "cases"}
    assert len({r[0] for r in ROWS}) == len(ROWS)


@pytest.mark.parametrize("argv,code,phrase", [pytest.param(a, c, p, id=i) for i, a, c, p in ROWS])
def test_bad_command_line_is_refused_before_any_work(argv, code, phrase, workspace, capsys):
    before = _snapshot(workspace)
    argv = [a.replace("{port}", str(_free_port())) for a in argv]
    t0 = time.perf_counter()
    got = cli.main(argv)
    dt = time.perf_counter() - t0
    err = capsys.readouterr().err
    assert got == code, err
    assert phrase in err, err
    assert "Traceback" not in err and "internal error" not in err
    assert dt < 10.0, dt                                # refused before any mesh, sample or simulation
    assert _snapshot(workspace) == before               # no file of the user's changed, nothing added


def test_an_unanswering_scheduler_is_refused_within_the_timeout():
    """A routable address where nothing answers (a non-routed test network, RFC 5737): refused by
    the connection timeout, not Dask's 30 s."""
    from masv.validation import ValidationError
    from verification.commands_common import SCHEDULER_TIMEOUT_S, check_scheduler

    t0 = time.perf_counter()
    with pytest.raises(ValidationError, match="^--scheduler: no Dask scheduler answers"):
        check_scheduler("tcp://192.0.2.1:8786")
    assert time.perf_counter() - t0 < SCHEDULER_TIMEOUT_S + 2.0


@pytest.mark.skipif(os.geteuid() == 0, reason="root can write anywhere")
@pytest.mark.parametrize("argv", [[*SWEEP, "--out", "ro/out"], ["export", "nastran", *SE, "-o", "ro/out"],
                                  ["figures", *SE, "--out", "ro"], ["convergence", *SE, "--out", "ro/k.png"],
                                  ["baseline", "update", *RS, "--into", "ro/b"]])
def test_a_read_only_folder_is_refused_before_any_work(argv, workspace, capsys):
    (workspace / "ro").mkdir()
    os.chmod(workspace / "ro", 0o555)
    try:
        assert cli.main(argv) == 2
        assert "not writable" in capsys.readouterr().err
    finally:
        os.chmod(workspace / "ro", 0o755)


# -- what is accepted ----------------------------------------------------------------------------

def test_a_png_masv_wrote_may_be_replaced_a_users_may_not(tmp_path):
    from matplotlib.figure import Figure

    from masv.validation import ValidationError
    from verification.commands_common import check_output_file, check_output_pngs, png_is_ours, png_metadata

    fig = Figure(figsize=(1, 1))
    fig.add_subplot().plot([0, 1])
    ours, theirs = tmp_path / "x-a.png", tmp_path / "x-b.png"
    fig.savefig(ours, format="png", metadata=png_metadata())
    fig.savefig(theirs, format="png")
    assert png_is_ours(ours) and not png_is_ours(theirs)
    check_output_file(ours, "--out", suffix=".png")
    with pytest.raises(ValidationError, match="not written by masv"):
        check_output_file(theirs, "--out", suffix=".png")
    theirs.rename(tmp_path / "other.png")
    check_output_pngs(tmp_path, "x-")                   # only masv's own x-*.png left
    with pytest.raises(ValidationError, match="not written by masv"):
        check_output_pngs(tmp_path, "oth")


def test_negative_values_with_an_exponent_are_read_as_values():
    from verification.commands_common import join_negative_values

    opts = {"--amplitudes", "--f-min"}
    assert join_negative_values(["greenrun", "--amplitudes", "-5e-5,2e-4", "--quick"], opts) == \
        ["greenrun", "--amplitudes=-5e-5,2e-4", "--quick"]
    assert join_negative_values(["frf", "--f-min", "-.5"], opts) == ["frf", "--f-min=-.5"]
    assert join_negative_values(["verify", "--quick", "-x"], opts) == ["verify", "--quick", "-x"]


def test_verify_runs_every_config(workspace, capsys):
    """Two --config files: both cases run (not silently the last)."""
    other = workspace / "other.toml"
    other.write_text((workspace / "case.toml").read_text().replace('name = "rs25-simplex"', 'name = "second"', 1))
    assert cli.main(["verify", "--config", "case.toml", "--config", "other.toml", "--out", "rep"]) == 0
    doc = json.loads((workspace / "rep" / "results.json").read_text())
    assert [c["name"] for c in doc["cases"]] == ["rs25-simplex", "second"]


def test_no_lock_file_is_left_in_the_users_folders(tmp_path):
    """Publishing a new report, replacing it, and merging into a user's folder: the folders hold the
    report and the user's files only (no .<out>.masv-lock beside, no .masv-lock inside)."""
    from verification.checks import CaseResult, relative_check
    from verification.report import write_report

    r = CaseResult("case A", checks=[relative_check("V2", "f_p", "Hz", 7.8, "Eq. 9", 7.8, "MASV", 1e-3)])
    write_report([r], tmp_path / "rep", command="a", settings={})
    write_report([r], tmp_path / "rep", command="b", settings={})
    assert sorted(os.listdir(tmp_path)) == ["rep"]
    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / "thesis.tex").write_text("x")
    write_report([r], mine, command="c", settings={}, force=True)
    assert sorted(os.listdir(mine)) == [".masv-report", "report.html", "report.txt", "results.json", "thesis.tex"]


def test_the_lock_still_serialises_two_publishers(tmp_path):
    """While one run holds the lock on --out's folder, a second waits (and says so)."""
    import fcntl
    import threading

    from verification.checks import CaseResult, relative_check
    from verification.report import write_report

    r = CaseResult("case A", checks=[relative_check("V2", "f_p", "Hz", 7.8, "Eq. 9", 7.8, "MASV", 1e-3)])
    fd = os.open(tmp_path, os.O_RDONLY | os.O_DIRECTORY)
    fcntl.flock(fd, fcntl.LOCK_EX)
    said, done = [], threading.Event()
    t = threading.Thread(target=lambda: (write_report([r], tmp_path / "rep", command="w", settings={},
                                                      progress=said.append), done.set()))
    t.start()
    time.sleep(1.0)
    assert not done.is_set() and any("waiting for it to finish" in s for s in said)
    os.close(fd)                                        # the first run ends
    t.join(30)
    assert done.is_set() and (tmp_path / "rep" / "report.html").is_file()


# -- the terminal --------------------------------------------------------------------------------

def _results():
    from verification.checks import CaseResult, Finding, relative_check

    long = "frequency response x_a[E1-yaw]/i_c[E1-pitch] over the V8 band, largest relative error " * 2
    ok = [relative_check(f"V{k}", f"{long} {j}", "Hz", 9.5, "FEM", 9.5 * (1 + 1e-4 * j), "MASV", 5e-3)
          for k in range(1, 12) for j in range(12)]
    bad = relative_check("V8", long, "Hz", 9.5, "Exudyn", 9.9, "MASV", 5e-3)
    case = CaseResult("core-stage-hotfire", "a long description " * 10, checks=ok + [bad])
    case.findings = [Finding("a warning " * 30, "warning", "V3"), Finding("a critical finding " * 20, "critical", "V6"),
                     Finding("an info finding", "info", "V8")]
    return [case, copy.deepcopy(case)]


def test_the_summary_fits_100_columns_failures_first_then_one_line_per_id():
    from verification.report import format_summary, format_table

    res = _results()
    text = format_summary(res)
    lines = text.splitlines()
    assert max(len(x) for x in lines) <= 100
    first_case = lines[:lines.index("")]
    fail = next(i for i, x in enumerate(first_case) if x.lstrip().startswith("FAIL V8"))
    crit = next(i for i, x in enumerate(first_case) if "CRITICAL [V6]" in x)
    warn = next(i for i, x in enumerate(first_case) if "WARNING [V3]" in x)
    ids = [i for i, x in enumerate(first_case) if x.startswith("  V")]
    assert fail < crit < warn < min(ids)
    assert len(ids) == 11                              # V1..V11, one line each (133 checks)
    assert lines[-1].endswith("NOT ALL PASSED, 2 CRITICAL FINDINGS")
    assert "1 info finding" in text
    assert len(format_table(res).splitlines()) > 2 * 133          # --all: every row


def test_a_case_that_could_not_run_shows_its_error_within_100_columns():
    from verification.checks import CaseResult
    from verification.report import format_summary

    broken = CaseResult("single-engine", error="RuntimeError: " + "the eigensolver did not converge " * 8)
    lines = format_summary([broken]).splitlines()
    assert lines[1].startswith("  ERROR: RuntimeError: the eigensolver") and max(map(len, lines)) <= 100
    assert lines[-1].endswith("NOT ALL PASSED")
