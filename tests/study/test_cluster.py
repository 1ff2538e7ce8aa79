"""A study on a local Dask cluster of two workers gives the rows of the serial run."""

from __future__ import annotations

import copy
import importlib

import pandas as pd
from distributed import get_task_stream

import pathlearn as pl

from .conftest import N_FAILED, TINY, without_wall_times


def test_two_workers_give_the_rows_of_the_serial_run(serial, tmp_path):
    table, _ = serial
    with pl.study.connect(workers=2) as client:
        assert len(client.nthreads()) == 2 and set(client.nthreads().values()) == {1}
        with get_task_stream(client) as stream:
            on_cluster = pl.study.run(copy.deepcopy(TINY), client, out=tmp_path, progress=False)
        warm = client.run(lambda: importlib.import_module("pathlearn.study.jobs")._warm)
    assert list(warm.values()) == [True, True]  # each worker compiled (or loaded) the kernels before its first job
    tasks = [t for t in stream.data if t["key"].startswith("pathlearn-")]
    assert len({t["worker"] for t in tasks}) == 2  # both did work
    assert sum(t["key"].startswith("pathlearn-job-") for t in tasks) == len(table)
    assert sum(t["key"].startswith("pathlearn-identify-") for t in tasks) == 2  # once per robot, not per job
    pd.testing.assert_frame_equal(without_wall_times(on_cluster), without_wall_times(table))  # bit for bit, the failures too
    assert on_cluster["error"].notna().sum() == N_FAILED
    pd.testing.assert_frame_equal(pd.read_parquet(tmp_path / "results.parquet"), on_cluster)
    assert "on 2 Dask workers" in (tmp_path / "summary.md").read_text()
