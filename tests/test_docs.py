"""The documentation site: generated from the code, and built by MkDocs with warnings as errors."""
from __future__ import annotations

import argparse
import importlib.util
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

from verification import tolerances
from verification.cli import build_parser

ROOT = Path(__file__).resolve().parent.parent


def _hooks():
    spec = importlib.util.spec_from_file_location("docs_hooks", ROOT / "docs" / "hooks.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


HOOKS = _hooks()


def _subparsers():
    action = next(a for a in build_parser()._actions if isinstance(a, argparse._SubParsersAction))
    return action.choices


def test_cli_reference_has_every_command_and_every_option():
    text = HOOKS.cli_reference()
    for name, sub in _subparsers().items():
        assert f"## masv {name}\n" in text, name
        for action in sub._actions:
            for opt in action.option_strings:
                if opt not in ("-h", "--help"):
                    assert f"`{opt}`" in text.split(f"## masv {name}\n", 1)[1], (name, opt)


def test_cli_reference_follows_the_parser(monkeypatch):
    """A parser change shows in the reference without editing any page."""
    from verification import cli

    original = cli.build_parser

    def changed():
        p = original()
        sub = next(a for a in p._actions if isinstance(a, argparse._SubParsersAction))
        sub.choices["cases"].add_argument("--only-probe", help="a probe option, 5 %% of it")
        return p

    monkeypatch.setattr(cli, "build_parser", changed)
    assert "| `--only-probe` `ONLY_PROBE` | a probe option, 5 % of it |" in HOOKS.cli_reference()


def test_tolerance_table_has_every_tolerance_with_its_value():
    text = HOOKS.tolerance_table()
    for name, value in tolerances.ALL.items():
        row = next(line for line in text.splitlines() if line.startswith(f"| `{name}` |"))
        shown = re.search(r"\| `[^`]+` \| `([^`]+)` \|", row).group(1)
        assert eval(shown, {}) == pytest.approx(value), name          # the source expression itself


def test_every_page_in_the_nav_exists_and_every_example_is_included():
    nav = (ROOT / "mkdocs.yml").read_text()
    pages = re.findall(r":\s+([\w/.-]+\.md)\s*$", nav, re.M)
    assert pages and all((ROOT / "docs" / p).is_file() for p in pages)
    tutorials = " ".join((ROOT / "docs" / "tutorials" / p).read_text() for p in
                         [q.name for q in (ROOT / "docs" / "tutorials").glob("*.md")])
    for example in (ROOT / "examples").glob("*.py"):
        assert f'--8<-- "examples/{example.name}"' in tutorials, example.name


@pytest.mark.slow
def test_site_builds_with_warnings_as_errors(tmp_path):
    p = subprocess.run([sys.executable, "-m", "mkdocs", "build", "--strict", "--site-dir", str(tmp_path / "site")],
                       cwd=ROOT, capture_output=True, text=True, timeout=600,
                       env={**os.environ, "NO_MKDOCS_2_WARNING": "1"})
    assert p.returncode == 0, p.stdout + p.stderr
    assert "WARNING" not in p.stderr
    site = tmp_path / "site"
    cli = (site / "reference" / "cli" / "index.html").read_text()
    assert "masv verify" in cli and "--baselines" in cli
    assert "pendulum_frequency_hz" in (site / "reference" / "api" / "masv" / "index.html").read_text()
    assert "load_resonance_frequency_hz" in (site / "tutorials" / "simplex_resonances" / "index.html").read_text()
    assert not _unresolved_and_external(site)


def _unresolved_and_external(site: Path) -> list:
    """Local links and resources of the built pages that do not resolve, and resources (scripts,
    styles, images, fonts) loaded from elsewhere: the site must work offline.  Links to other
    sites (``<a href="https://...">``) are allowed.  ``404.html`` is served at the site's root
    with absolute paths, so it is left out."""
    bad = []
    for page in site.rglob("*.html"):
        if page.name == "404.html" and page.parent == site:
            continue
        for tag, url in re.findall(r'<(\w+)[^>]*?\b(?:href|src)="([^"]*)"', page.read_text()):
            if url.startswith(("http://", "https://", "//")):
                if tag != "a":
                    bad.append((page.relative_to(site).as_posix(), url))
                continue
            path = url.split("#")[0].split("?")[0]
            if not path or url.startswith(("mailto:", "data:", "javascript:")):
                continue
            target = page.parent / path
            if not (target / "index.html" if path.endswith("/") else target).exists():
                bad.append((page.relative_to(site).as_posix(), url))
    return bad


TOP_DIRS = ("masv", "fem_models", "multibody", "verification", "tests", "benchmarks", "docs", "examples")


def test_readme_is_a_short_guide_with_the_two_commands():
    text = (ROOT / "README.md").read_text()
    assert len(text.splitlines()) <= 300
    ci = (ROOT / ".ci" / "run").read_text()
    test_cmd = next(line for line in ci.splitlines() if "pytest" in line and not line.startswith("#"))
    assert "python -m pip install . && masv verify" in text
    assert test_cmd.split("&&", 1)[1].strip() in text            # the README's test command is what CI runs


def _named_paths(text: str):
    for m in re.finditer(r"`((?:%s)/[A-Za-z0-9_./-]*[A-Za-z0-9_])`" % "|".join(TOP_DIRS), text):
        yield m.group(1)


def test_every_repository_path_named_in_readme_and_docs_exists():
    sources = [ROOT / "README.md", *sorted((ROOT / "docs").rglob("*.md"))]
    missing = [(src.relative_to(ROOT).as_posix(), p) for src in sources for p in _named_paths(src.read_text())
               if not (ROOT / p).exists()]
    assert not missing


def test_the_site_link_check_finds_broken_links_and_remote_resources(tmp_path):
    (tmp_path / "guide").mkdir()
    (tmp_path / "guide" / "index.html").write_text("ok")
    (tmp_path / "index.html").write_text(
        '<a href="guide/">fine</a><a href="https://example.org/">a link out</a><a href="#top">here</a>'
        '<a href="missing/">broken</a><script src="https://cdn.example.org/x.js"></script><img src="fig.png">')
    assert sorted(_unresolved_and_external(tmp_path)) == [
        ("index.html", "fig.png"), ("index.html", "https://cdn.example.org/x.js"), ("index.html", "missing/")]
