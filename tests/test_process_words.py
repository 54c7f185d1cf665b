"""The project speaks of itself only: no process words in what users read or run.

How and when the project was built (issue numbers, work sessions, who ran what beside whom, branch
names used as history, the machine's load while someone measured) belongs in commit messages, not
in the README, the documentation, the code, the tests, the benchmarks or the case files.  A line
that *measures* the machine's load (``os.getloadavg``, ``/proc/loadavg``) is not prose about it.
"""
from __future__ import annotations

import re
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
SCOPE = ("README.md", "docs", "examples", "masv", "multibody", "fem_models", "verification", "tests", "benchmarks")
#: Files whose words are not the project's own (third-party test data and its licence).
FOREIGN = ("tests/data/",)
THIS = "tests/test_process_words.py"

RULES = {
    "an issue number": r"\bissues?\s+#?\d+|\b(?:see|in|fixes|closes|ticket|PR|pull request)\s+#\d+\b",
    "a work session": r"\bsessions?\b",
    "who leads": r"(?i:\bthe lead\b(?!-)|\blead developer\b)|\bCEO\b",
    "a branch as history": (r"\b(?:this|that|the other|another|my|our|feature) branch\b"
                            r"|\bbranch(?:es)? [a-z][a-z0-9_-]*\d\b"
                            r"|\b(?:on|of|from) main\b(?! (?:process|thread|loop|module|program))"
                            r"|\bmain \([0-9a-f]{7,40}\)"
                            r"|\b(?:before|after) (?:the|this|that) merges?\b"),
    "the machine's load": r"\bload[ ]averages?\b|\b(?:at|under|beside) load \d",
    "who ran what beside whom": (r"\b(?:engineer|developer)s?'s? (?:jobs?|runs?)\b"
                                 r"|\bheavy[- ]?(?:job[- ]?)?(?:lock|queue)\b|heavy\.lock"
                                 r"|\bbeside (?:two|three|four|other|another|the other)\b[^.\n]*\bjobs?\b"),
}
#: Phrases that look like a rule but are the project's own subject.
ALLOWED = re.compile(r"\b(?:browser|dask|http|client|playwright) sessions?\b|scope=[\"']session[\"']", re.I)
MEASURES_LOAD = re.compile(r"getloadavg|/proc/loadavg|load_average_1min")


def _files():
    out = subprocess.run(["git", "ls-files", "-z", "--", *SCOPE, "*.toml"], cwd=ROOT, capture_output=True,
                         check=True).stdout.decode().split("\0")
    for name in filter(None, out):
        if name == THIS or name.startswith(FOREIGN):
            continue
        path = ROOT / name
        try:
            yield name, path.read_text(encoding="utf-8")
        except (UnicodeDecodeError, FileNotFoundError):
            continue                      # binary data (meshes, .npz, OP4) or a file deleted in the tree


def offending_lines(text: str):
    """``(rule, line number, line)`` of every process word in ``text``."""
    compiled = {name: re.compile(p, re.I if name != "who leads" else 0) for name, p in RULES.items()}
    for k, line in enumerate(text.splitlines(), 1):
        cleaned = ALLOWED.sub("", line)
        for name, rx in compiled.items():
            if rx.search(cleaned) and not (name == "the machine's load" and MEASURES_LOAD.search(line)):
                yield name, k, line.strip()


@pytest.mark.parametrize("text, rule", [
    ("measured in the fourth session", "a work session"),
    ("the fix of issue 12 (see #12)", "an issue number"),
    ("RBE2 (default, the lead's rigid fittings)", "who leads"),
    ("on this branch, against main (29b8df2)", "a branch as history"),
    ("at load 3-5 beside two other engineers' jobs", "the machine's load"),
    ("nice 10 beside two other engineers' jobs", "who ran what beside whom"),
    ("under the heavy-job lock", "who ran what beside whom"),
])
def test_each_rule_catches_its_words(text, rule):
    assert rule in {r for r, _, _ in offending_lines(text)}


@pytest.mark.parametrize("text", [
    "a browser session drives the report", "the main process waits for the worker",
    "the stick branch of the tanh law", "print(os.getloadavg())", "the lead-lag compensator",
    "under a load of 5 kN on the gimbal", "the phase lead of the DPF filter",
])
def test_the_projects_own_words_pass(text):
    assert not list(offending_lines(text))


def test_no_process_words_in_the_project():
    found = [f"{name}:{k}: [{rule}] {line[:120]}" for name, text in _files() for rule, k, line in offending_lines(text)]
    assert not found, "process words (they belong in commit messages):\n" + "\n".join(found)
