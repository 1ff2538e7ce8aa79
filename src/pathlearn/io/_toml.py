"""Reading a TOML file (robot descriptions, study files) with one kind of error for each fault."""

from __future__ import annotations

import tomllib
from pathlib import Path

from ..errors import FormatError


def load_toml(path: Path, *, name: str) -> dict:
    """The contents of the TOML file ``path``. ``FileNotFoundError`` (under the argument ``name``)
    for a missing file or a folder, :class:`~pathlearn.FormatError` naming the file for one that
    is not valid TOML or not UTF-8 text."""
    if not path.is_file():
        raise FileNotFoundError(f"{name}: {'a folder, not a file' if path.is_dir() else 'no such file'}: {str(path)!r}")
    try:
        with path.open("rb") as fh:
            return tomllib.load(fh)
    except tomllib.TOMLDecodeError as exc:
        raise FormatError(f"{path}: not a valid TOML file ({exc})") from None
    except UnicodeDecodeError:
        raise FormatError(f"{path}: not a TOML file: not UTF-8 text") from None
