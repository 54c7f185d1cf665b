"""benchmarks/results.py: a benchmark replaces only its own section of RESULTS.md, atomically."""
from __future__ import annotations

import importlib.util
import os
import threading
from pathlib import Path

import pytest

HERE = Path(__file__).resolve().parent.parent


def _results():
    spec = importlib.util.spec_from_file_location("bench_results", HERE / "benchmarks" / "results.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


R = _results()
META = {"rev": "abc1234", "where": "test machine", "when": "2026-01-01 00:00 UTC"}


def test_record_replaces_its_own_section_and_keeps_the_others(tmp_path):
    f = tmp_path / "RESULTS.md"
    R.record("a", "A", "alpha 1", "python benchmarks/a.py", path=f, **META)
    R.record("b", "B", "beta 1", "python benchmarks/b.py --x", path=f, **META)
    R.record("a", "A", "alpha 2", "python benchmarks/a.py", path=f, **META)
    text = f.read_text()
    assert text.startswith(R.HEADER)
    assert "alpha 1" not in text and text.count("alpha 2") == 1 and text.count("beta 1") == 1
    assert text.index("alpha 2") < text.index("beta 1")          # replaced in place, not appended
    assert "- Regenerate: `python benchmarks/b.py --x`" in text and "- Source revision: abc1234" in text
    assert not [p for p in tmp_path.iterdir() if p.name.endswith(".tmp")]


def test_text_outside_sections_is_kept(tmp_path):
    f = tmp_path / "RESULTS.md"
    f.write_text("# Mine\n\nhand-written note\n")
    R.record("a", "A", "alpha", "cmd", path=f, **META)
    assert f.read_text().startswith("# Mine\n\nhand-written note\n")


def test_concurrent_writers_both_land(tmp_path):
    f = tmp_path / "RESULTS.md"
    names = [f"s{i}" for i in range(8)]
    threads = [threading.Thread(target=R.record, args=(n, n, f"body of {n}", "cmd"), kwargs={"path": f, **META})
               for n in names]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    text = f.read_text()
    assert all(text.count(f"body of {n}") == 1 for n in names)


def test_run_records_what_main_printed_only_on_success(tmp_path, monkeypatch, capsys):
    f = tmp_path / "RESULTS.md"
    monkeypatch.setenv("MASV_BENCH_RESULTS", str(f))

    def ok(argv):
        print("figure 42.0 s", argv)
        return 0

    def failing(argv):
        print("half a result")
        return 1

    assert R.run(ok, "ok", "OK", ["--n", "3"]) == 0
    assert R.run(failing, "bad", "Bad", []) == 1
    with pytest.raises(ZeroDivisionError):
        R.run(lambda argv: 1 / 0, "boom", "Boom", [])
    text = f.read_text()
    assert "figure 42.0 s ['--n', '3']" in text and "--n 3`" in text
    assert "half a result" not in text and "boom" not in text
    assert "figure 42.0 s" in capsys.readouterr().out          # still printed as usual


def test_disabled_and_child_runs_write_nothing(tmp_path, monkeypatch):
    monkeypatch.setenv("MASV_BENCH_RESULTS", "0")
    monkeypatch.chdir(tmp_path)
    assert R.run(lambda argv: 0, "x", "X", []) == 0
    monkeypatch.setenv("MASV_BENCH_RESULTS", str(tmp_path / "R.md"))
    assert R.run(lambda argv: 0, None, "X", []) == 0
    assert not os.listdir(tmp_path)


def test_the_shipped_results_have_one_complete_section_per_benchmark():
    text = (HERE / "benchmarks" / "RESULTS.md").read_text()
    for name in ("verify", "multibody", "import", "fem", "fem-sweep", "frf", "sweep", "greenrun"):
        begin, end = f"<!-- section: {name} -->", f"<!-- end section: {name} -->"
        assert text.count(begin) == 1 and text.count(end) == 1, name
        body = text[text.index(begin):text.index(end)]
        assert "- Regenerate: `" in body and "- Source revision: " in body and "- Machine: " in body, name
