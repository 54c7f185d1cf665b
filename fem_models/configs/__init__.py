"""Hardware configurations shipped with the suite (TOML, layout of :mod:`fem_models.hardware`).

* ``single-engine``: one engine, pitch + yaw actuators, post-and-arms backup structure;
* ``core-stage-ambient``: four engines, eight actuators, post/beam/ring thrust structure, no thrust;
* ``core-stage-hotfire``: the same hardware at 1.86 MN per engine (differs only in thrust).

These files are the only copy of the shipped hardware: the embedded verification cases name them
(``hardware = "core-stage-ambient"`` in ``verification/cases/*.toml``).
"""
from __future__ import annotations

from pathlib import Path

from masv.validation import ValidationError

from ..hardware import Hardware, load_hardware

CONFIG_DIR = Path(__file__).resolve().parent


def config_names() -> list[str]:
    """Names of the shipped configurations."""
    return sorted(p.stem for p in CONFIG_DIR.glob("*.toml"))


def config_path(name: str) -> Path:
    """Path of the shipped configuration ``name`` (with or without ``.toml``)."""
    stem = name[:-5] if name.endswith(".toml") else name
    path = CONFIG_DIR / f"{stem}.toml"
    if not path.is_file():
        raise ValidationError("config", f"unknown configuration {name!r}; known: {config_names()}")
    return path


def load_config(name: str) -> Hardware:
    """The :class:`~fem_models.hardware.Hardware` of the shipped configuration ``name``."""
    return load_hardware(config_path(name))
