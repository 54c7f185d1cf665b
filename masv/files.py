"""Files: atomic writing (a result file is either the complete new one or the old one, never
half) and reading TOML input with errors that name the file."""
from __future__ import annotations

import contextlib
import os
import tempfile
import tomllib
from pathlib import Path

from .validation import ValidationError


def read_toml(path) -> dict:
    """Parse the TOML file ``path``; unreadable or malformed files raise a ValidationError naming it."""
    path = Path(path)
    try:
        return tomllib.loads(path.read_text(encoding="utf-8"))
    except OSError as exc:
        raise ValidationError(str(path), f"cannot read file ({exc.strerror})") from exc
    except tomllib.TOMLDecodeError as exc:
        raise ValidationError(str(path), f"malformed TOML ({exc})") from exc


@contextlib.contextmanager
def atomic_path(path, suffix: str = ""):
    """Yield a temporary path in the target's directory; on success move it over ``path``.

    On any exception the temporary file is removed and ``path`` is left untouched.
    ``suffix`` keeps writers that append an extension (``numpy.savez``) pointed at the same file.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp" + suffix, dir=path.parent)
    os.close(fd)
    try:
        yield Path(tmp)
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        raise


def atomic_write_text(path, text: str) -> None:
    """Write ``text`` to ``path`` atomically (UTF-8)."""
    with atomic_path(path) as tmp:
        tmp.write_text(text, encoding="utf-8")


def atomic_write_bytes(path, data: bytes) -> None:
    """Write ``data`` to ``path`` atomically."""
    with atomic_path(path) as tmp:
        tmp.write_bytes(data)
