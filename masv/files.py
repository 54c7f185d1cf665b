"""Files: atomic writing (a result file is either the complete new one or the old one, never
half) and reading TOML input with errors that name the file."""
from __future__ import annotations

import contextlib
import os
import tempfile
import tomllib
from pathlib import Path

from .validation import ValidationError


#: Largest TOML input read (a case or hardware file is a few kB; this stops reading a wrong, huge file).
MAX_TOML_BYTES = 16 * 2**20


def read_toml(path) -> dict:
    """Parse the TOML file ``path`` (UTF-8, an optional byte-order mark is accepted).

    A file that cannot be read, is larger than ``MAX_TOML_BYTES``, is not UTF-8 (Latin-1, UTF-16,
    binary) or is not TOML raises a :class:`ValidationError` naming the file and what is wrong.
    """
    path = Path(path)
    try:
        if path.is_dir():
            raise ValidationError(str(path), "is a directory, expected a TOML file", path=path)
        size = path.stat().st_size
        if size > MAX_TOML_BYTES:
            raise ValidationError(str(path), f"file of {size} bytes is too large for a TOML input "
                                             f"(limit {MAX_TOML_BYTES} bytes)", path=path)
        raw = path.read_bytes()
    except OSError as exc:
        raise ValidationError(str(path), f"cannot read file ({exc.strerror or exc})", path=path) from exc
    if raw.startswith(b"\xef\xbb\xbf"):
        raw = raw[3:]
    if raw.startswith((b"\xff\xfe", b"\xfe\xff")):
        raise ValidationError(str(path), "the file is UTF-16 encoded; save it as UTF-8", path=path)
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ValidationError(str(path), f"not a UTF-8 text file (invalid byte 0x{raw[exc.start]:02x} at offset "
                                         f"{exc.start}; save it as UTF-8)", path=path) from exc
    if "\x00" in text:
        raise ValidationError(str(path), "not a text file (contains NUL bytes); expected UTF-8 TOML", path=path)
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ValidationError(str(path), f"malformed TOML ({exc})", path=path) from exc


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
