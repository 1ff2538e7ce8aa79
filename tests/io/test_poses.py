"""pl.io.read_poses: one pose per row, q_1 .. q_n, in rad or degrees; errors name file, row and column."""

from __future__ import annotations

import numpy as np
import pytest

import pathlearn as pl

LIMITS = pl.sim.ManutecR3().limits
POSES = np.array([[0.1, 0.2, 0.3, 0.4, 0.5, 0.6], [-0.1, -0.2, 1.0, 0.0, 1.2, -0.5], [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]])
Q = [f"q_{i}" for i in range(1, 7)]


def test_poses_read_back_exactly_in_rad_and_degrees(tmp_path, write_csv):
    rad = write_csv(tmp_path / "p.csv", ["name", *Q], [[f"p{k}", *row] for k, row in enumerate(POSES)])
    before = rad.read_bytes()
    poses = pl.io.read_poses(rad, limits=LIMITS)
    np.testing.assert_array_equal(poses, POSES)  # shortest round-trip floats; the name column ignored
    assert rad.read_bytes() == before
    deg = write_csv(tmp_path / "d.csv", Q, np.degrees(POSES))
    np.testing.assert_allclose(pl.io.read_poses(deg, degrees=True), POSES, rtol=0, atol=1e-15)
    assert pl.io.read_poses(rad, n_joints=3).shape == (3, 3)


def test_named_columns_and_parquet(tmp_path, write_csv):
    pytest.importorskip("pyarrow")
    import pyarrow as pa
    import pyarrow.parquet as pq

    pq.write_table(pa.table({f"A{i}": POSES[:, i - 1] for i in range(1, 7)}), tmp_path / "p.parquet")
    np.testing.assert_array_equal(pl.io.read_poses(tmp_path / "p.parquet", columns={"q": "A{}"}), POSES)


def test_bad_files_name_the_file_row_and_column(tmp_path, write_csv):
    none = write_csv(tmp_path / "none.csv", ["a_1", "a_2"], [[0.0, 0.0]])
    with pytest.raises(pl.FormatError, match=r"none.csv: no column 'q_1'; the file's columns are 'a_1', 'a_2'; a pose file has one pose per row"):
        pl.io.read_poses(none)
    empty = write_csv(tmp_path / "empty.csv", Q, [])
    with pytest.raises(pl.FormatError, match=r"empty.csv: no data row, expected at least one pose \(a row of q_1, q_2"):
        pl.io.read_poses(empty)
    text = write_csv(tmp_path / "text.csv", Q, [POSES[0], [*POSES[1, :3], "x", *POSES[1, 4:]]])
    with pytest.raises(pl.FormatError, match=r"text.csv: line 3, column 'q_4': 'x' is not a number, expected an angle \(rad\)"):
        pl.io.read_poses(text)
    with pytest.raises(FileNotFoundError, match="no such file"):
        pl.io.read_poses(tmp_path / "missing.csv")


def test_poses_outside_the_limits_are_refused_naming_the_cell(tmp_path, write_csv):
    far = POSES.copy()
    far[1, 2] = 3.0  # beyond joint 3's limit of the r3
    path = write_csv(tmp_path / "far.csv", Q, far)
    with pytest.raises(pl.LimitError, match=r"far.csv: line 3, column 'q_3': 3 rad is above the joint's position limits \[-\S+, \S+\] rad") as caught:
        pl.io.read_poses(path, limits=LIMITS)
    assert (caught.value.sample, caught.value.joint) == (1, 2)
    deg = write_csv(tmp_path / "far_deg.csv", Q, np.degrees(far))
    with pytest.raises(pl.LimitError, match=r"line 3, column 'q_3': 171.887 deg \(3 rad\) is above the joint's position limits \[-\S+, \S+\] deg"):
        pl.io.read_poses(deg, degrees=True, limits=LIMITS)
    five = write_csv(tmp_path / "five.csv", Q[:5], POSES[:, :5])
    with pytest.raises(pl.ShapeError, match=r"five.csv: 5 joint columns \(q_1 .. q_5\), expected 6, one per joint of the limits"):
        pl.io.read_poses(five, limits=LIMITS)
    with pytest.raises(TypeError, match="limits: expected a pathlearn.JointLimits"):
        pl.io.read_poses(path, limits=(0, 1))
