"""A study's results folder, written as jobs finish.

::

    OUT/
      jobs/KEY.parquet          one finished job's row, written when it finishes (KEY: spec.job_key)
      jobs/KEY.failed.parquet   a job that failed: its row with the error (run again on resume)
      results.parquet           every job of the study, one row each, in the grid's order
      summary.md, *.png         the summary and its figures (summary.py)
      study.json                the study as read (every axis, the training, the measures)
      .pathlearn-study          marks the folder as a study's (the command line reuses only such)

A job file is written to a temporary name and renamed, so an interrupted study leaves only
whole rows; a study run again into the same folder skips every job whose ``KEY.parquet`` exists.
"""

from __future__ import annotations

import json
import os
from importlib import import_module
from pathlib import Path
from typing import Any

__all__ = ["MARKER", "RESULTS", "ResultsFolder", "dtypes", "frame", "read_results", "require"]

#: The file that marks a folder as a study's results folder.
MARKER = ".pathlearn-study"
#: The table of every job of the study, written when the study ends.
RESULTS = "results.parquet"
#: The optional packages a study needs, by the module imported: the extra that installs them.
EXTRA = {"pandas": "pandas", "pyarrow": "pyarrow", "distributed": "dask[distributed]", "dask": "dask[distributed]"}


def require(module: str):
    """``import module``, or an ImportError naming the extra that installs it (``pathlearn[study]``)."""
    try:
        return import_module(module)
    except ImportError:
        raise ImportError(f"a study needs {EXTRA.get(module, module)}, which is not installed: pip install pathlearn[study]") from None


def frame(rows: list[dict[str, Any]], columns: dict[str, str]):
    """The pandas DataFrame of ``rows`` with exactly ``columns`` (name -> dtype), in that order."""
    pd = require("pandas")
    return pd.DataFrame.from_records(rows, columns=list(columns)).astype(columns)


class ResultsFolder:
    """The results folder ``out`` (made if missing) of a study whose rows have ``columns``."""

    def __init__(self, out, columns: dict[str, str]):
        self.out = Path(out)
        self.jobs = self.out / "jobs"
        self.columns = columns
        self.jobs.mkdir(parents=True, exist_ok=True)
        require("pyarrow")

    def start(self, study) -> None:
        """Mark the folder and write ``study.json`` (the study as read)."""
        (self.out / MARKER).write_text("written by pathlearn study; results.parquet, summary.md and jobs/ are its files\n")
        described = {
            "name": study.name,
            "methods": list(study.methods),
            "robots": list(study.robots),
            "learning": study.learning,
            "training": study.training,
            "paths": list(study.paths),
            "measure": study.measure,
        }
        _replace(self.out / "study.json", (json.dumps(described, indent=1) + "\n").encode())

    def finished(self) -> set[str]:
        """The keys of the jobs whose rows are here without an error."""
        return {p.name[: -len(".parquet")] for p in self.jobs.glob("*.parquet") if not p.name.endswith(".failed.parquet")}

    def write(self, row: dict[str, Any]) -> Path:
        """Write one finished job's row (``KEY.parquet``, or ``KEY.failed.parquet`` with an error)."""
        key = row["key"]
        failed = row["error"] is not None
        path = self.jobs / f"{key}{'.failed' if failed else ''}.parquet"
        tmp = self.jobs / f".{key}.{os.getpid()}.tmp"
        frame([row], self.columns).to_parquet(tmp, index=False, store_schema=False)  # 6 kB, not 25 kB: the dtypes are known
        os.replace(tmp, path)
        if not failed:
            (self.jobs / f"{key}.failed.parquet").unlink(missing_ok=True)
        return path

    def read(self, keys) -> dict[str, dict[str, Any]]:
        """The rows of the finished jobs ``keys``, by key."""
        pd = require("pandas")
        out = {}
        for key in keys:
            table = pd.read_parquet(self.jobs / f"{key}.parquet")
            out[key] = {name: _plain(value) for name, value in table.iloc[0].items()}
        return out

    def write_results(self, table) -> Path:
        """``results.parquet``: the study's table, replaced whole."""
        path = self.out / RESULTS
        tmp = self.out / f".{RESULTS}.{os.getpid()}.tmp"
        table.to_parquet(tmp, index=False)
        os.replace(tmp, path)
        return path


def read_results(out):
    """Every row in the results folder ``out`` as a DataFrame: ``results.parquet`` when the study
    ended, else (an interrupted study) the rows of ``jobs/`` finished so far, failed ones too."""
    pd = require("pandas")
    out = Path(out)
    if (out / RESULTS).is_file():
        return pd.read_parquet(out / RESULTS)
    files = sorted((out / "jobs").glob("*.parquet"))
    if not files:
        raise FileNotFoundError(f"out: no results in {out} (neither {RESULTS} nor jobs/*.parquet)")
    table = pd.concat([pd.read_parquet(f) for f in files], ignore_index=True)
    return table.astype(dtypes(table.columns))


def dtypes(columns) -> dict[str, str]:
    """The dtypes of a row's ``columns`` (:func:`~.jobs.row_columns`: the figures are float64)."""
    from .jobs import AXES, TAIL

    known = {**AXES, **TAIL}
    return {c: known.get(c, "float64") for c in columns}


def _plain(value):
    """A value read back from a table as the job wrote it: None for a missing one, Python scalars."""
    pd = require("pandas")
    if value is None or value is pd.NA or (isinstance(value, float) and value != value):
        return None
    return value.item() if hasattr(value, "item") else value


def _replace(path: Path, data: bytes) -> None:
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    tmp.write_bytes(data)
    os.replace(tmp, path)
