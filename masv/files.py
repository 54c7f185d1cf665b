"""Files: atomic writing (a result file is either the complete new one or the old one, never
half) and reading TOML and ``.npz`` input with errors that name the file."""
from __future__ import annotations

import contextlib
import os
import tempfile
import tomllib
from pathlib import Path

import numpy as np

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


def read_npz(path, format_name: str, format_version: int, required) -> dict:
    """All arrays of the ``.npz`` file ``path`` after checking its format fields and required arrays.

    A missing, truncated or corrupt file, one that is not an ``.npz`` archive, a wrong
    ``format_name``/``format_version`` or a missing array raises a :class:`ValidationError` naming
    the file (and the field) and what is wrong; never a traceback.  Pickled objects are refused.
    """
    path = Path(path)
    try:
        data = np.load(path, allow_pickle=False)
    except FileNotFoundError as exc:
        raise ValidationError(str(path), "file not found", path=path) from exc
    except IsADirectoryError as exc:
        raise ValidationError(str(path), "is a directory, expected an .npz file", path=path) from exc
    except OSError as exc:
        raise ValidationError(str(path), f"cannot read file ({exc.strerror or exc})", path=path) from exc
    except Exception as exc:    # numpy raises ValueError, EOFError, zipfile.BadZipFile, pickle errors...
        raise ValidationError(str(path), f"not a readable .npz file ({type(exc).__name__}: {exc})", path=path) from exc
    if not isinstance(data, np.lib.npyio.NpzFile):
        raise ValidationError(str(path), "not an .npz archive (a single .npy array or other data)", path=path)
    try:
        with data:
            d = {k: data[k] for k in data.files}
    except Exception as exc:    # truncated member, CRC error, zlib error, object arrays
        raise ValidationError(str(path), f"corrupt or truncated .npz file ({type(exc).__name__}: {exc})", path=path) from exc
    if "format_name" not in d:
        raise ValidationError(f"{path}:format_name", f"missing: expected {format_name!r} (not a {format_name} file)", path=path)
    if d["format_name"].shape != () or str(d["format_name"]) != format_name:
        raise ValidationError(f"{path}:format_name", f"expected {format_name!r}, got {str(d['format_name'])[:60]!r}", path=path)
    v = d.get("format_version")
    if v is None or v.shape != () or not np.issubdtype(v.dtype, np.integer) or int(v) != format_version:
        got = "nothing" if v is None else str(v)[:40]
        raise ValidationError(f"{path}:format_version", f"expected {format_version}, got {got}", path=path)
    for key in required:
        if key not in d:
            raise ValidationError(f"{path}:{key}", "missing from the file", path=path)
    return d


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
