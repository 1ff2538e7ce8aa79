"""Running a study in this process: its rows, a job that fails, the results folder, resuming."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pandas as pd
import pytest

import pathlearn as pl
import pathlearn.study.runner as runner
from pathlearn.study.store import frame

from .conftest import N_FAILED, N_JOBS, TINY, without_wall_times


def test_one_row_per_job_in_the_grid_order_with_every_axis_and_figure(serial):
    table, _ = serial
    study = pl.study.read_spec(TINY)
    assert len(table) == N_JOBS
    assert table["key"].tolist() == [pl.study.job_key(job) for job in study.jobs]
    assert list(table.columns) == list(pl.study.row_columns(study.measure))
    ok = table[table["error"].isna()]
    assert len(ok) == N_JOBS - N_FAILED
    assert set(ok["method"]) == {"eq4", "ours", "learn"} and set(ok["payload_kg"]) == {5.0, 25.0}
    # learning or a feedforward brings the encoders' error down far below that without learning
    assert (ok["gain_encoder_pose"] > 20).all() and (ok["without_encoder_pose_mm"] > 5).all()
    assert np.allclose(ok["gain_true_pose"], ok["without_true_pose_mm"] / ok["true_pose_mm"])
    assert (ok["iterations"] == 2).all() and (ok["wall_s"] > 0).all()
    # the jobs of one path share its run without learning: the same figures whatever the method
    for _, same in ok.groupby(["payload_kg", "speed_m_s"]):
        assert same["without_encoder_pose_mm"].nunique() == 1


def test_a_job_that_raises_is_recorded_and_the_study_goes_on(serial):
    table, _ = serial
    failed = table[table["error"].notna()]
    assert len(failed) == N_FAILED and set(failed["shape"]) == {"line"}
    assert failed["error"].str.startswith("the path: LimitError: path: sample 0 at [2.9, 0.0, 0.5] m is out of the arm's reach").all()
    assert failed["encoder_pose_mm"].isna().all() and failed["n_samples"].isna().all()


def test_one_job_alone_gives_its_row_of_the_study(serial):
    table, _ = serial
    study = pl.study.read_spec(TINY)
    k = 4  # the first robot, the second speed, ours: identified and trained again for it alone
    alone = frame([pl.study.run_job(study.jobs[k])], pl.study.row_columns(study.measure))
    pd.testing.assert_frame_equal(without_wall_times(alone), without_wall_times(table.iloc[[k]].reset_index(drop=True)))


def test_the_results_folder_holds_the_table_the_summary_and_a_file_per_job(serial):
    table, out = serial
    pd.testing.assert_frame_equal(pd.read_parquet(out / "results.parquet"), table)
    pd.testing.assert_frame_equal(pl.study.read_results(out), table)
    assert len(list((out / "jobs").glob("*.failed.parquet"))) == N_FAILED
    assert len(list((out / "jobs").glob("*.parquet"))) == N_JOBS
    summary = (out / "summary.md").read_text()
    assert "# Study: tiny" in summary and f"{N_JOBS} jobs: {N_JOBS} run now" in summary and f"{N_FAILED} failed" in summary
    assert "![error against speed, encoder](error-vs-speed-encoder.png)" in summary and (out / "error-vs-speed-true.png").stat().st_size > 10_000
    assert "out of the arm's reach" in summary


@pytest.fixture
def counted(monkeypatch):
    """The jobs the in-process runner evaluates, in order (their path's speed and method)."""
    calls = []
    evaluate = runner.evaluate

    def counting(job, *args):
        calls.append((job["path"]["speed_m_s"], job["method"]))
        return evaluate(job, *args)

    monkeypatch.setattr(runner, "evaluate", counting)
    return calls


def test_a_resumed_study_runs_only_the_missing_and_the_failed_jobs(serial, tmp_path, counted):
    table, out = serial
    resumed = tmp_path / "resumed"
    (resumed / "jobs").mkdir(parents=True)
    for f in (out / "jobs").glob("*.parquet"):
        (resumed / "jobs" / f.name).write_bytes(f.read_bytes())
    gone = table.iloc[[0, 4]]  # two finished jobs whose rows are lost
    for key in gone["key"]:
        (resumed / "jobs" / f"{key}.parquet").unlink()
    again = pl.study.run(TINY, out=resumed, progress=False, summary=False)
    assert len(counted) == 2 + N_FAILED
    assert sorted(counted[:2]) == sorted(zip(gone["speed_m_s"], gone["method"]))
    pd.testing.assert_frame_equal(without_wall_times(again), without_wall_times(table))
    kept = ~again["key"].isin(gone["key"]) & again["error"].isna()
    pd.testing.assert_series_equal(again["wall_s"][kept], table["wall_s"][kept])  # read back, not run again
    counted.clear()
    pl.study.run(TINY, out=resumed, progress=False, summary=False)
    assert len(counted) == N_FAILED  # only the failed ones are tried again


def test_an_interrupted_study_keeps_what_finished(tmp_path, monkeypatch):
    calls = []
    evaluate = runner.evaluate

    def interrupted(job, *args):
        if len(calls) == 3:
            raise KeyboardInterrupt
        calls.append(job)
        return evaluate(job, *args)

    monkeypatch.setattr(runner, "evaluate", interrupted)
    spec = dict(TINY, paths=TINY["paths"][:1])
    with pytest.raises(KeyboardInterrupt):
        pl.study.run(spec, out=tmp_path, progress=False)
    assert not (tmp_path / "results.parquet").exists()
    kept = pl.study.read_results(tmp_path)
    assert sorted(kept["key"]) == sorted(pl.study.job_key(job) for job in calls)
    monkeypatch.setattr(runner, "evaluate", evaluate)
    done = pl.study.run(spec, out=tmp_path, progress=False, summary=False)
    assert len(done) == 12 and done["error"].isna().all()


def test_a_missing_extra_says_what_to_install(without, tmp_path):
    without("pandas")
    with pytest.raises(ImportError, match=r"a study needs pandas, which is not installed: pip install pathlearn\[study\]"):
        pl.study.run(TINY, progress=False)
    without("distributed")
    with pytest.raises(ImportError, match=r"a study needs dask\[distributed\], which is not installed: pip install pathlearn\[study\]"):
        with pl.study.connect(workers=1):
            pass


def test_import_pathlearn_loads_neither_dask_nor_pandas():
    code = "import sys, pathlearn as pl, pathlearn.cli\npl.study.read_spec\nprint(sorted(m for m in ('dask', 'distributed', 'pandas') if m in sys.modules))"
    out = subprocess.run([sys.executable, "-c", code], check=True, capture_output=True, text=True).stdout
    assert out.strip() == "[]"
