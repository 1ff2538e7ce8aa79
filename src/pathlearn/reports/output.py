"""The files ``pathlearn demo`` writes, and which of them it may overwrite.

The demo writes its report, figures and JSON, and lists them in the output folder's
:data:`MANIFEST`. A later demo overwrites the files a manifest lists (so that re-running into
the same folder works) and touches no other file; a file of the same name that no demo wrote is
the user's, and :func:`foreign_files` names it so that the command line can refuse to overwrite it.
"""

from __future__ import annotations

import json
from pathlib import Path

from .figures import FIGURES
from .report import REPORT

#: The output folder's list of the files earlier demos wrote (JSON: a list of paths).
MANIFEST = ".pathlearn-demo.json"
#: Name of the JSON in the output folder when no other path is given.
DEFAULT_JSON = "results.json"


def demo_files(out: Path, json_path: Path) -> list[Path]:
    """Every file the demo writes for the output folder ``out`` and the JSON ``json_path``."""
    return [out / REPORT, *(out / name for name in FIGURES.values()), json_path]


def _key(out: Path, path: Path) -> str:
    """``path`` relative to ``out`` when inside it (the folder may move), else absolute."""
    path, out = path.resolve(), out.resolve()
    return str(path.relative_to(out)) if path.is_relative_to(out) else str(path)


def _listed(out: Path) -> set[str]:
    """The files the manifest in ``out`` lists; none when there is no readable manifest."""
    try:
        listed = json.loads((out / MANIFEST).read_text())
    except (OSError, ValueError):
        return set()
    return {str(v) for v in listed} if isinstance(listed, list) else set()


def foreign_files(out: Path, json_path: Path) -> list[Path]:
    """The files the demo would overwrite that exist and that no earlier demo wrote."""
    listed = _listed(out)
    return [p for p in demo_files(out, json_path) if p.exists() and _key(out, p) not in listed]


def record(out: Path, json_path: Path) -> None:
    """Add the files the demo is about to write to the manifest in ``out``."""
    keys = _listed(out) | {_key(out, p) for p in demo_files(out, json_path)}
    (out / MANIFEST).write_text(json.dumps(sorted(keys), indent=1) + "\n")
