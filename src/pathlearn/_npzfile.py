"""Saved models and filters: ``.npz`` arrays plus one JSON metadata record, never pickle.

:func:`read` turns every way a file can be wrong (empty, truncated, bit-flipped, not a zip,
bad JSON, another format or version, missing keys, bad values) into one
:class:`~pathlearn.FormatError` that names the file and what is wrong.
"""

from __future__ import annotations

import json
import os
import secrets
import zipfile
import zlib
from contextlib import contextmanager
from pathlib import Path

import numpy as np

from .errors import FormatError

__all__ = ["existing", "npz_path", "write", "read", "reading"]


def npz_path(path) -> Path:
    """``path`` with ``.npz`` appended if it has another suffix (the name a file is written to)."""
    path = Path(path)
    return path if path.suffix == ".npz" else path.with_name(path.name + ".npz")


def existing(path) -> Path:
    """The file to read for the name ``path``: ``path`` itself if it is a file (whatever its
    suffix: a foreign file is then refused by name), else ``path`` with ``.npz`` appended if
    that is one; ``FileNotFoundError`` naming ``path`` as given otherwise."""
    given = Path(path)
    for candidate in (given, npz_path(given)):
        if candidate.is_file():
            return candidate
    what = "a folder, not a file" if given.is_dir() else "no such file"
    raise FileNotFoundError(f"path: {what}: {str(given)!r}")


def write(path, meta: dict, arrays: dict) -> Path:
    """Write ``arrays`` and the JSON record ``meta`` to ``path`` (``.npz`` appended); returns the path.

    The file is written next to its final name and renamed into place, so that a failure (a
    full disk, Ctrl-C) leaves the file that was there, or none, never a partial one.
    """
    path = npz_path(path)
    temporary = path.with_name(f".{path.name}.{secrets.token_hex(4)}.tmp")
    try:
        with temporary.open("xb") as fh:
            np.savez(fh, metadata=np.array(json.dumps(meta)), **arrays)
        os.replace(temporary, path)
    finally:
        temporary.unlink(missing_ok=True)
    return path


def read(path, fmt: str, versions: tuple[int, ...]) -> tuple[Path, dict, dict]:
    """Read a file written by :func:`write` as format ``fmt`` of one of ``versions``.

    Returns ``(path, meta, arrays)`` with every array loaded (so that corruption shows here).

    Raises
    ------
    FileNotFoundError
        Neither ``path`` nor ``path`` with ``.npz`` appended is a file (:func:`existing`).
    FormatError
        Anything else wrong with the file, naming it.
    """
    path = existing(path)
    try:
        with zipfile.ZipFile(path) as archive:  # np.load reads members without checking their CRC
            damaged = archive.testzip()
        if damaged is not None:
            raise FormatError(f"{path}: damaged: the checksum of its member {damaged!r} does not match (a changed or corrupted file)")
        with np.load(path, allow_pickle=False) as data:
            arrays = {key: data[key] for key in data.files}
    except FormatError:
        raise
    except (OSError, ValueError, EOFError, zipfile.BadZipFile, zlib.error, KeyError, NotImplementedError, RuntimeError) as exc:
        # a damaged header can claim a zip version or an encryption that zipfile does not support
        raise FormatError(f"{path}: not a readable pathlearn .npz file ({type(exc).__name__}: {exc})") from None
    if "metadata" not in arrays:
        raise FormatError(f"{path}: not a pathlearn file: it has no 'metadata' record (arrays: {sorted(arrays)})")
    try:
        meta = json.loads(str(arrays.pop("metadata")))
    except json.JSONDecodeError as exc:
        raise FormatError(f"{path}: its metadata is not valid JSON ({exc})") from None
    if not isinstance(meta, dict) or meta.get("format") != fmt or meta.get("format_version") not in versions:
        got = (meta.get("format"), meta.get("format_version")) if isinstance(meta, dict) else type(meta).__name__
        expected = " or ".join(str(v) for v in versions)
        raise FormatError(f"{path}: expected a {fmt} file of format version {expected}, got {got!r}")
    return path, meta, arrays


@contextmanager
def reading(path: Path):
    """Turn missing keys and bad values met while building the object into a ``FormatError`` naming ``path``."""
    try:
        yield
    except KeyError as exc:
        raise FormatError(f"{path}: the key {exc} is missing") from None
    except (TypeError, ValueError, IndexError) as exc:
        raise FormatError(f"{path}: {exc}") from None
