"""Test-run options shared by every test module.

Slow tests (``@pytest.mark.slow``): a test is marked slow when it takes more than 5 s on an idle
2-core machine and cannot be made cheaper without weakening what it asserts (a full core-stage
case, a browser session, a fine mesh...).  The default ``python -m pytest -q`` deselects them so
that the everyday run stays under 3 minutes; ``--run-slow`` runs everything (what CI runs, the
README's test command), and ``-m slow`` runs only the slow set.
"""
from __future__ import annotations

import pytest


def pytest_addoption(parser):
    parser.addoption("--run-slow", action="store_true", default=False,
                     help="also run the tests marked slow (CI and the README's test command do)")


def pytest_collection_modifyitems(config, items):
    if config.getoption("--run-slow") or config.getoption("-m"):
        return                               # everything, or the user's own marker expression
    keep, slow = [], []
    for item in items:
        (slow if item.get_closest_marker("slow") is not None else keep).append(item)
    if slow:
        config.hook.pytest_deselected(items=slow)
        items[:] = keep
