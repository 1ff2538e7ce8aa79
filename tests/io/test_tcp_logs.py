"""A sensor's TCP logs: read_tcp_log / write_tcp_log round trips, their errors, and TcpLog's wait."""

from __future__ import annotations

import threading
import time

import numpy as np
import pytest

import pathlearn as pl


def _measurement(orientation: bool = False) -> pl.TcpMeasurement:
    rng = np.random.default_rng(4)
    t = 12.5 + np.cumsum(rng.uniform(0.5e-3, 2e-3, 40))  # the sensor's clock, with gaps
    quat = None
    if orientation:
        quat = rng.normal(size=(40, 4))
        quat /= np.linalg.norm(quat, axis=1, keepdims=True)
    return pl.TcpMeasurement(t, rng.normal(0.0, 0.5, (40, 3)), quat)


@pytest.mark.parametrize("suffix", [".csv", ".parquet"])
@pytest.mark.parametrize("orientation", [False, True])
def test_a_log_reads_back_bit_for_bit_in_metres(tmp_path, suffix, orientation):
    m = _measurement(orientation)
    back = pl.io.read_tcp_log(pl.io.write_tcp_log(tmp_path / f"log{suffix}", m))
    np.testing.assert_array_equal(back.time, m.time)
    np.testing.assert_array_equal(back.position, m.position)
    assert (back.orientation is None) == (not orientation)
    if orientation:
        np.testing.assert_allclose(back.orientation, m.orientation, rtol=0, atol=1e-15)


def test_millimetres_are_read_as_metres(tmp_path):
    path = tmp_path / "mm.csv"
    path.write_text("t,X,Y,Z\n0.0,1000,-250,12.5\n0.001,1001,-250,12.5\n")
    m = pl.io.read_tcp_log(path, unit="mm", columns={"time": "t", "x": "X", "y": "Y", "z": "Z"})
    np.testing.assert_allclose(m.position, [[1.0, -0.25, 0.0125], [1.001, -0.25, 0.0125]], rtol=1e-15)
    np.testing.assert_array_equal(m.time, [0.0, 0.001])


@pytest.mark.parametrize(
    ("text", "match"),
    [
        ("time,x,y\n0,1,2\n1,1,2\n", r"no column 'z'"),
        ("time,x,y,z\n0,1,2,3\n", r"1 data row, expected at least 2"),
        ("time,x,y,z\n0,1,2,3\n0,1,2,3\n", r"line 3, column 'time': 0.0 s after 0.0 s, expected strictly increasing"),
        ("time,x,y,z\n0,1,2,3\n1,1,nan,3\n", r"line 3, column 'y': 'nan' is not a finite number"),
        ("time,x,y,z,qw,qx\n0,1,2,3,1,0\n1,1,2,3,1,0\n", r"no column 'qy'.*all four of qw, qx, qy, qz or none"),
        ("time,x,y,z,qw,qx,qy,qz\n0,1,2,3,1,0,0,0\n1,1,2,3,2,0,0,0\n", r"line 3: the quaternion .* has norm 2, expected 1"),
    ],
)
def test_a_bad_log_names_the_file_row_and_column(tmp_path, text, match):
    path = tmp_path / "bad.csv"
    path.write_text(text)
    with pytest.raises(pl.FormatError, match=match):
        pl.io.read_tcp_log(path)
    assert path.read_text() == text


def test_bad_arguments_are_named(tmp_path):
    with pytest.raises(ValueError, match=r"unit: expected one of 'm', 'mm', got 'cm'"):
        pl.io.read_tcp_log(tmp_path / "x.csv", unit="cm")
    with pytest.raises(ValueError, match=r"pattern: expected a file name with \{run\}"):
        pl.io.TcpLog(str(tmp_path / "run.csv"))
    with pytest.raises(ValueError, match=r"pattern: .* is not a file name with only \{run\}"):
        pl.io.TcpLog(str(tmp_path / "run{run}{other}.csv"))
    with pytest.raises(ValueError, match=r"wait: expected"):
        pl.io.TcpLog(str(tmp_path / "run{run}.csv"), wait=-1)
    with pytest.raises(TypeError, match=r"measurement: expected a pathlearn.TcpMeasurement, got dict"):
        pl.io.write_tcp_log(tmp_path / "x.csv", {})
    pl.io.write_tcp_log(tmp_path / "x.csv", _measurement())
    with pytest.raises(FileExistsError):
        pl.io.write_tcp_log(tmp_path / "x.csv", _measurement())


def test_tcp_log_reads_one_file_per_run_and_waits_for_the_next(tmp_path):
    m0, m1 = _measurement(), _measurement(True)
    pl.io.write_tcp_log(tmp_path / "run0.csv", m0)
    told = []
    sensor = pl.io.TcpLog(str(tmp_path / "run{run}.csv"), wait=20.0, on_wait=told.append)
    assert isinstance(sensor, pl.TcpSensor)
    np.testing.assert_array_equal(sensor.measure(None).position, m0.position)
    assert told == []  # it was there: nothing awaited
    writer = threading.Timer(0.5, lambda: pl.io.write_tcp_log(tmp_path / "run1.csv", m1))
    writer.start()
    started = time.monotonic()
    got = sensor.measure(None)
    writer.join()
    assert time.monotonic() - started >= 0.4
    np.testing.assert_array_equal(got.position, m1.position)
    assert len(told) == 1 and "run1.csv" in told[0] and "run 1" in told[0]
    with pytest.raises(FileNotFoundError, match=r"sensor log: no file .*other0.csv' for run 0 after 0 s"):
        pl.io.TcpLog(str(tmp_path / "other{run}.csv"), wait=0).measure(None)
