"""Studies: grids of learn-and-evaluate jobs across robots, paths, speeds and methods, on Dask.

::

    results = pl.study.run("study.toml")                      # in this process
    with pl.study.connect(workers=2) as client:               # a local cluster (or scheduler="tcp://host:8786")
        results = pl.study.run("study.toml", client, out="results/")

:func:`read_spec` reads a study file (:mod:`.spec` shows the layout); :func:`run` runs its jobs
(:mod:`.jobs`: each a small dict spec, one row each) and returns a pandas DataFrame; with
``out`` it writes each row as its job finishes, skips the jobs already there, and ends with
``results.parquet`` and a Markdown summary with figures (:mod:`.store`, :mod:`.summary`).

Needs the extra ``pathlearn[study]`` (dask, distributed, pandas, pyarrow); this package loads
without them, and what needs one says ``pip install pathlearn[study]``.
"""

from .jobs import WALL_COLUMNS, row_columns, run_job
from .runner import connect, run
from .spec import METHODS, REGIONS, Study, job_key, read_spec
from .store import read_results
from .summary import write_summary

__all__ = ["METHODS", "REGIONS", "WALL_COLUMNS", "Study", "connect", "job_key", "read_results", "read_spec", "row_columns", "run", "run_job", "write_summary"]
