"""Path files (joint and Cartesian) resampled to the robot's period in a reported step, and
command files for a controller that replays them."""

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

import pathlearn as pl


@pytest.fixture(scope="module")
def kin():
    return pl.kinematics.manutec_r3_kinematics()


@pytest.fixture(scope="module")
def circle(kin):
    """A small circle around the r3's home at 10 ms (a CAM tool's rate), orientation turning slowly."""
    x, y, z = kin.position(pl.kinematics.MANUTEC_R3_HOME)
    base = pl.paths.circle(center=(x, y + 0.05, z), radius=0.05, speed=0.2, settle=0.0, dt=0.01)
    turn = Rotation.from_rotvec(np.outer(np.linspace(0.0, 0.2, base.n_samples), [0.0, 0.0, 1.0]))
    return pl.paths.Path(dt=0.01, position=base.position, rotation=(turn * Rotation.from_matrix(base.rotation)).as_matrix(), name="circle")


def write_cartesian(write_csv, path, p: pl.paths.Path, *, start=0.0, quaternions=True):
    t = start + np.arange(p.n_samples) * p.dt
    wxyz = Rotation.from_matrix(p.rotation).as_quat()[:, [3, 0, 1, 2]]
    header = ["time", "x", "y", "z", *(["qw", "qx", "qy", "qz"] if quaternions else [])]
    rows = [[t[k], *p.position[k], *(wxyz[k] if quaternions else [])] for k in range(p.n_samples)]
    return write_csv(path, header, rows)


def test_a_joint_path_at_another_period_is_resampled_and_says_so(tmp_path, write_csv, kin, circle):
    q = np.asarray(pl.paths.to_joints(circle, kin, q0=pl.kinematics.MANUTEC_R3_HOME))
    path = write_csv(tmp_path / "joints.csv", ["time", *(f"q_{i}" for i in range(1, 7))], [[0.01 * k, *row] for k, row in enumerate(q)])
    read = pl.io.read_path(path, dt=0.008)
    assert read.kind == "joint" and read.cartesian is None
    assert read.source == path and read.source_dt == 0.01 and read.source_rows == q.shape[0] and read.start_time == 0.0
    assert read.resampled_from == 0.01 and read.dt == 0.008 and read.joints.dt == 0.008
    np.testing.assert_array_equal(read.joints, pl.paths.resample(pl.TimeSeries(q, 0.01), 0.008))
    assert read.n_samples == read.joints.shape[0]
    assert (
        read.note
        == f"{path}: joint path, {q.shape[0]} rows every 10 ms, resampled to {read.n_samples} samples every 8 ms (cubic spline; the last sample holds the end)"
    )
    assert str(read) == read.note


def test_a_joint_path_at_the_robots_period_is_taken_as_it_is(tmp_path, write_csv):
    q = np.column_stack([np.linspace(0, 1, 50), np.linspace(0, -1, 50)])
    path = write_csv(tmp_path / "joints.csv", ["time", "q_1", "q_2"], [[f"{5 + 0.004 * k:.3f}", *row] for k, row in enumerate(np.degrees(q))])
    read = pl.io.read_path(path, dt=0.004, degrees=True)
    assert read.resampled_from is None and read.joints.dt == 0.004 and read.start_time == 5.0
    np.testing.assert_allclose(read.joints, q, rtol=1e-15, atol=1e-16)
    assert read.note.endswith("50 rows every 4 ms, already at the robot's period: not resampled")


def test_a_cartesian_path_is_resampled_with_slerp_and_turned_into_joints_by_kinematics(tmp_path, write_csv, kin, circle):
    path = write_cartesian(write_csv, tmp_path / "tcp.csv", circle, start=3.0)
    read = pl.io.read_path(path, dt=0.008)
    assert read.kind == "cartesian" and read.joints is None and read.cartesian.name == "tcp"
    expected = pl.paths.resample(circle, 0.008)
    np.testing.assert_allclose(read.cartesian.position, expected.position, rtol=0, atol=1e-14)
    np.testing.assert_allclose(read.cartesian.rotation, expected.rotation, rtol=0, atol=1e-12)
    assert "cubic spline for the positions, slerp for the orientations" in read.note

    with_joints = pl.io.read_path(path, dt=0.008, kinematics=kin, q0=pl.kinematics.MANUTEC_R3_HOME)
    q = pl.paths.to_joints(with_joints.cartesian, kin, q0=pl.kinematics.MANUTEC_R3_HOME)
    np.testing.assert_array_equal(with_joints.joints, q)
    assert with_joints.joints.dt == 0.008


def test_a_joint_path_gets_its_tcp_path_from_kinematics(tmp_path, write_csv, kin):
    q = pl.kinematics.MANUTEC_R3_HOME + np.outer(np.linspace(0, 0.1, 30), np.ones(6))
    path = write_csv(tmp_path / "joints.csv", ["time", *(f"q_{i}" for i in range(1, 7))], [[0.008 * k, *row] for k, row in enumerate(q)])
    read = pl.io.read_path(path, dt=0.008, kinematics=kin, name="sweep")
    p, R = kin.forward(q)
    np.testing.assert_array_equal(read.cartesian.position, p)
    np.testing.assert_array_equal(read.cartesian.rotation, R)
    assert read.cartesian.name == "sweep" and read.cartesian.dt == 0.008


def test_a_cartesian_path_without_quaternions_takes_the_orientation_given(tmp_path, write_csv, circle):
    path = write_cartesian(write_csv, tmp_path / "tcp.csv", pl.paths.resample(circle, 0.008), quaternions=False)
    down = pl.io.read_path(path, dt=0.008)
    np.testing.assert_array_equal(down.cartesian.rotation[5], pl.paths.ORIENTATIONS["downside"])
    up = pl.io.read_path(path, dt=0.008, orientation="upside")
    np.testing.assert_array_equal(up.cartesian.rotation[5], pl.paths.ORIENTATIONS["upside"])


def test_quaternions_are_scalar_first_and_normalised(tmp_path, write_csv):
    # a quarter turn about z, written with 4 decimals (norm 0.99999..)
    rows = [[0.0, 1.0, 0.0, 1.0, 0.7071, 0.0, 0.0, 0.7071], [0.01, 1.01, 0.0, 1.0, 0.7071, 0.0, 0.0, 0.7071]]
    read = pl.io.read_path(write_csv(tmp_path / "q.csv", ["time", "x", "y", "z", "qw", "qx", "qy", "qz"], rows), dt=0.01)
    np.testing.assert_allclose(read.cartesian.rotation[0], [[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]], atol=1e-12)


def test_columns_and_kind_choose_what_to_read(tmp_path, write_csv):
    rows = [[0.01 * k, 0.1 * k, -0.1 * k, 1.0 + 0.01 * k, 0.0, 1.0] for k in range(5)]
    path = write_csv(tmp_path / "both.csv", ["t", "A1", "A2", "X", "Y", "Z"], rows)
    joints = pl.io.read_path(path, dt=0.01, columns={"time": "t", "q": ["A1", "A2"], "x": "X", "y": "Y", "z": "Z"}, kind="joint")
    np.testing.assert_array_equal(joints.joints, [[r[1], r[2]] for r in rows])
    tcp = pl.io.read_path(path, dt=0.01, columns={"time": "t", "x": "X", "y": "Y", "z": "Z"})
    np.testing.assert_array_equal(tcp.cartesian.position, [r[3:] for r in rows])


@pytest.mark.parametrize("suffix", [".csv", ".parquet"])
def test_commands_written_read_back_exactly_as_a_joint_path(tmp_path, r3_run, suffix):
    u = r3_run.command  # a TimeSeries at 8 ms
    out = pl.io.write_commands(tmp_path / f"u{suffix}", u, 0.008, limits=pl.sim.ManutecR3().limits)
    read = pl.io.read_path(out, dt=0.008, columns={"q": "command_{}"})
    assert read.resampled_from is None and read.source_dt == 0.008
    np.testing.assert_array_equal(read.joints, u)


def test_commands_files_have_the_documented_layout_and_refuse_to_overwrite(tmp_path):
    u = np.array([[0.0, 0.5], [0.25, -1e-17], [1.0 / 3.0, 2.0]])
    out = pl.io.write_commands(tmp_path / "u.csv", u, 0.004)
    assert out.read_text() == f"time,command_1,command_2\n0.0,0.0,0.5\n0.004,0.25,-1e-17\n0.008,{1 / 3!r},2.0\n"
    with pytest.raises(FileExistsError, match="pass overwrite=True"):
        pl.io.write_commands(out, u, 0.004)
    pl.io.write_commands(out, u, 0.004, degrees=True, columns={"time": "t", "command": "A{}"}, overwrite=True)
    assert out.read_text().splitlines()[:2] == ["t,A1,A2", f"0.0,0.0,{float(np.degrees(0.5))!r}"]


def test_a_path_file_is_left_as_it_was(tmp_path, write_csv, circle):
    path = write_cartesian(write_csv, tmp_path / "tcp.csv", circle)
    before = path.read_bytes()
    pl.io.read_path(path, dt=0.004)
    assert path.read_bytes() == before


@pytest.mark.parametrize("suffix", [".csv", ".parquet"])
def test_a_cartesian_path_written_reads_back(tmp_path, suffix):
    t = np.arange(50) * 0.004
    rotation = Rotation.from_rotvec(np.column_stack([np.sin(t), 0.3 * t, -t])).as_matrix()  # turning, every sign of qw
    tcp = pl.paths.Path(dt=0.004, position=np.column_stack([np.cos(t), np.sin(t), t]), rotation=rotation, name="spiral")
    out = pl.io.write_path(tmp_path / f"tcp{suffix}", tcp)
    read = pl.io.read_path(out, dt=0.004)
    assert read.kind == "cartesian" and read.resampled_from is None and read.source_rows == 50
    np.testing.assert_array_equal(read.cartesian.position, tcp.position)
    np.testing.assert_allclose(read.cartesian.rotation, rotation, atol=1e-15)


def test_a_cartesian_path_file_has_the_documented_layout(tmp_path):
    tcp = pl.paths.line((0.5, 0.0, 0.5), (0.6, 0.0, 0.5), 0.1, dt=0.01, settle=0.0)
    out = pl.io.write_path(tmp_path / "line.csv", tcp)
    lines = out.read_text().splitlines()
    assert lines[0] == "time,x,y,z,qw,qx,qy,qz" and len(lines) == tcp.n_samples + 1
    assert lines[1] == "0.0,0.5,0.0,0.5,0.0,1.0,0.0,0.0"  # the gripper downside: 180 degrees about x
    with pytest.raises(FileExistsError, match="pass overwrite=True"):
        pl.io.write_path(out, tcp)
    with pytest.raises(TypeError, match="tcp_path: expected a pathlearn.paths.Path, got ndarray"):
        pl.io.write_path(tmp_path / "other.csv", tcp.position)
