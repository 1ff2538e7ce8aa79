"""``pathlearn study`` end to end on a tiny study, and its refusals (exit 2, one line)."""

from __future__ import annotations

import re

import pandas as pd
import pytest

from pathlearn.cli import main

TINY_TOML = """\
[study]
name = "tiny"
methods = ["eq4", "learn"]
[learning]
iterations = 2
[training]
shape = "circle"
size = 0.05
speed = 0.3
[[paths]]
shape = "circle"
size = 0.05
speed = [0.2, 0.4]
[[paths]]
shape = "line"
size = 0.2
speed = 0.3
region = [3.0, 0.0, 0.5]   # out of reach: its two jobs fail
"""


@pytest.fixture
def study_file(tmp_path):
    path = tmp_path / "study.toml"
    path.write_text(TINY_TOML)
    return path


def call(capsys, *argv):
    code = main([str(a) for a in argv])
    captured = capsys.readouterr()
    return code, captured.out, captured.err


def test_a_study_on_a_local_cluster_writes_its_results_and_exits_1_for_failed_jobs(capsys, study_file, tmp_path):
    out = tmp_path / "results"
    code, stdout, stderr = call(capsys, "study", study_file, "--out", out, "--workers", "1", "--no-progress")
    assert code == 1
    assert stderr.strip() == f"pathlearn: 2 of 6 jobs failed; their errors are in the error column and in {out / 'summary.md'}"
    lines = stdout.splitlines()
    assert lines[0] == "mean pose error, encoder [mm], per method, payload and speed (over paths, seeds and periods):"
    assert lines[2].split()[:4] == ["eq4", "15", "200", "1"] and lines[5].split()[:4] == ["learn", "15", "400", "1"]
    assert f"6 jobs, 2 failed; wrote {out / 'results.parquet'}" in stdout
    table = pd.read_parquet(out / "results.parquet")
    assert len(table) == 6 and table["error"].notna().sum() == 2
    assert {p.name for p in out.iterdir()} >= {"results.parquet", "summary.md", "error-vs-speed-encoder.png", "study.json", "jobs", ".pathlearn-study"}
    # the same study again into the same folder: resumed (only the failed jobs run), same figures
    code, again, _ = call(capsys, "study", study_file, "--out", out, "--workers", "1", "--no-progress")
    assert code == 1 and again == stdout


def test_help_ends_with_an_example(capsys):
    with pytest.raises(SystemExit) as exit_:
        main(["study", "--help"])
    assert exit_.value.code == 0
    lines = capsys.readouterr().out.rstrip().splitlines()
    assert lines[-2] == "example:" and lines[-1] == "  pathlearn study examples/study.toml --out results --workers 2"


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--workers", "2", "--scheduler", "tcp://127.0.0.1:1"], r"--workers: not with --scheduler"),  # before connecting
        (["--scheduler", "tcp://127.0.0.1:1", "--timeout", "0.2"], r"--scheduler: cannot connect to tcp://127.0.0.1:1: "),
        (["--timeout", "0"], r"--timeout: expected a number of seconds > 0, got 0"),
    ],
)
def test_bad_cluster_options_exit_2_naming_the_flag(capsys, study_file, tmp_path, argv, message):
    code, _, err = call(capsys, "study", study_file, "--out", tmp_path / "r", "--no-progress", *argv)
    assert code == 2 and len(err.splitlines()) == 1
    assert re.match(f"pathlearn: error: {message}", err), err


def test_bad_inputs_exit_2_before_any_work(capsys, study_file, tmp_path, without):
    bad = tmp_path / "bad.toml"
    bad.write_text(TINY_TOML.replace("speed = [0.2, 0.4]", "speed = [0.2, -0.4]"))
    code, _, err = call(capsys, "study", bad, "--out", tmp_path / "r")
    assert code == 2 and err == f"pathlearn: error: {bad}: [[paths]][1].speed: expected a number > 0 m/s, got -0.4 (item 2)\n"
    code, _, err = call(capsys, "study", tmp_path / "missing.toml", "--out", tmp_path / "r")
    assert code == 2 and err == f"pathlearn: error: {tmp_path / 'missing.toml'}: no such file\n"
    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / "notes.txt").write_text("mine")
    code, _, err = call(capsys, "study", study_file, "--out", mine)
    assert (
        code == 2
        and err == f"pathlearn: error: --out: {mine} holds notes.txt, not written by pathlearn study; use --force to write there anyway, or another --out\n"
    )
    assert [p.name for p in mine.iterdir()] == ["notes.txt"]
    without("distributed")
    code, _, err = call(capsys, "study", study_file, "--out", tmp_path / "r")
    assert code == 2 and err == "pathlearn: error: a study needs dask[distributed], which is not installed: pip install pathlearn[study]\n"
    assert not (tmp_path / "r").exists()
