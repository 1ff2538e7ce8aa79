"""Robot description files: the issue's example loads to the right limits in rad, each kind
builds its robot, the simulator enforces a file's narrower limits, and every bad key or value is
a FormatError naming the file and the key."""

from __future__ import annotations

import json
import pickle
import re

import numpy as np
import pytest

import pathlearn as pl
from pathlearn.io.robot_file import RobotDescription

HAS_DH = hasattr(pl.kinematics, "from_dh")
HAS_URDF = hasattr(pl.kinematics, "from_urdf")
R3 = pl.sim.ManutecR3Parameters()
R3_DH_ROWS = [list(row) for row in zip(*(pl.kinematics.MANUTEC_R3_DH[k] for k in ("a", "alpha", "d", "theta_offset")))]

#: The issue's example (#10), kinematics aside (a URDF file of a KR16 is not at hand).
ISSUE = {
    "robot": {"name": "my-kr16", "joints": 6, "dt": 0.004, "units": "deg"},
    "limits": {
        "position_min": [-170, -190, -120, -185, -120, -350],
        "position_max": [170, 45, 156, 185, 120, 350],
        "speed": [156, 156, 156, 330, 330, 615],
        "acceleration": [600, 600, 600, 1200, 1200, 1800],
    },
    "connection": {"kind": "rsi", "port": 49152},
}
SIM = {"robot": {"joints": 6, "dt": 0.004}, "connection": {"kind": "sim"}}


def _value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, list):
        return "[" + ", ".join(_value(x) for x in v) + "]"
    return repr(float(v)) if isinstance(v, (float, np.floating)) else repr(int(v))


def toml(sections: dict) -> str:
    """TOML text of ``{section: {key: value}}`` (a value that is not a dict goes before the sections)."""
    top = [f"{k} = {_value(v)}" for k, v in sections.items() if not isinstance(v, dict)]
    parts = ["\n".join(top)] if top else []
    for name, keys in sections.items():
        if isinstance(keys, dict):
            parts.append(f"[{name}]\n" + "\n".join(f"{k} = {_value(v)}" for k, v in keys.items()))
    return "\n\n".join(parts) + "\n"


def edit(base: dict, *changes) -> dict:
    """A copy of ``base`` with ``(section, key, value)`` set (value ``...``: the key removed;
    key None: the whole section set to value, or removed)."""
    out = json.loads(json.dumps(base))
    for section, key, value in changes:
        if key is None:
            if value is ...:
                out.pop(section, None)
            else:
                out[section] = value
        elif value is ...:
            out[section].pop(key, None)
        else:
            out.setdefault(section, {})[key] = value
    return out


@pytest.fixture
def write(tmp_path):
    def write(sections: dict | str, name: str = "robot.toml"):
        path = tmp_path / name
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(sections if isinstance(sections, str) else toml(sections))
        return path

    return write


def standin_from_dh(table, *, tool_offset=(0.0, 0.0, 0.0), position_min=None, position_max=None):
    """What pl.kinematics.from_dh is specified to do, for six-axis tables (the Kinematics class)."""
    a, alpha, d, theta = np.asarray(table, dtype=float).T
    return pl.kinematics.Kinematics(d=d, a=a, alpha=alpha, theta_offset=theta, tool_offset=tool_offset, position_min=position_min, position_max=position_max)


@pytest.fixture
def dh_standin(monkeypatch):
    """pl.kinematics.from_dh replaced by the stand-in, recording its calls (the plumbing of read_robot)."""
    calls = []

    def from_dh(table, **options):
        calls.append((np.array(table), options))
        return standin_from_dh(table, **options)

    monkeypatch.setattr(pl.kinematics, "from_dh", from_dh, raising=False)
    return calls


# ------------------------------------------------------------------------------------- reading
def test_the_issues_example_in_degrees_loads_to_limits_in_rad(write):
    description = pl.io.read_robot(write(ISSUE))
    limits = description.limits
    assert isinstance(limits, pl.JointLimits)
    for key in ("position_min", "position_max", "speed", "acceleration"):
        np.testing.assert_allclose(getattr(limits, key), np.radians(ISSUE["limits"][key]), rtol=1e-15, atol=0)
    assert (description.name, description.joints, description.dt, description.kind) == ("my-kr16", 6, 0.004, "rsi")
    assert (description.port, description.host, description.sensor_type) == (49152, "0.0.0.0", "ImFree")
    assert description.home is None and description.resolution is None and description.kinematics is None
    assert description.source == write(ISSUE)


def test_radians_are_taken_as_they_are_and_home_follows_the_units(write):
    rad = edit(ISSUE, ("robot", "units", "rad"), *((("limits", k, list(np.radians(v))) for k, v in ISSUE["limits"].items())))
    a = pl.io.read_robot(write(rad, "rad.toml")).limits
    b = pl.io.read_robot(write(ISSUE, "deg.toml")).limits
    for key in ("position_min", "position_max", "speed", "acceleration"):
        np.testing.assert_allclose(getattr(a, key), getattr(b, key), rtol=1e-15)
    home = pl.io.read_robot(write(edit(ISSUE, ("robot", "home", [0, -90, 90, 0, 45, 0])), "home.toml")).home
    np.testing.assert_allclose(home, np.radians([0, -90, 90, 0, 45, 0]), rtol=1e-15)


def test_rsi_builds_an_unconnected_kuka_rsi_with_the_files_settings(write):
    path = write(
        edit(
            ISSUE,
            ("robot", "home", [0, -90, 90, 0, 45, 0]),
            ("robot", "resolution", 1e-5),
            ("connection", "host", "127.0.0.1"),
            ("connection", "sensor_type", "ImSen"),
        )
    )
    robot = pl.io.read_robot(path).build()
    assert type(robot) is pl.robots.KukaRsi and not robot.connected
    assert (robot.port, robot.host, robot.dt, robot.sensor_type) == (49152, "127.0.0.1", 0.004, "ImSen")
    np.testing.assert_allclose(robot.limits.speed, np.radians(ISSUE["limits"]["speed"]), rtol=1e-15)
    np.testing.assert_allclose(robot.home, np.radians([0, -90, 90, 0, 45, 0]), rtol=1e-15)
    np.testing.assert_array_equal(robot.resolution, np.full(6, 1e-5))
    assert robot.kinematics is None and isinstance(robot, pl.PositionControlledRobot)


def test_egm_builds_an_abb_egm_on_its_default_port(write):
    robot = pl.load_robot(write(edit(ISSUE, ("connection", "kind", "egm"), ("connection", "port", ...), ("robot", "dt", 0.008))))
    assert type(robot) is pl.robots.AbbEgm and not robot.connected
    assert (robot.port, robot.host, robot.dt, robot.n_joints) == (6511, "0.0.0.0", 0.008, 6)


def test_sim_builds_the_r3_at_the_files_period_with_its_own_limits(write):
    description = pl.io.read_robot(write(SIM))
    assert description.name == "robot"  # the file's stem
    robot = description.build()
    assert type(robot) is pl.sim.ManutecR3 and robot.dt == 0.004
    for key, own in (("position_min", R3.position_min), ("position_max", R3.position_max), ("speed", R3.speed_max), ("acceleration", R3.acceleration_max)):
        np.testing.assert_array_equal(getattr(robot.limits, key), own)
    np.testing.assert_array_equal(robot.kinematics.tool_offset, pl.kinematics.DEFAULT_TOOL_OFFSET)
    assert description.build() is not robot  # a new robot on every call


NARROW = edit(
    SIM,
    ("robot", "units", "deg"),
    ("limits", "position_max", [10, 135, 150, 270, 120, 270]),
    ("limits", "speed", [20, 85, 286, 177, 177, 234]),
)


def test_sim_takes_narrower_limits_and_keeps_the_r3s_where_none_are_given(write):
    robot = pl.load_robot(write(NARROW))
    np.testing.assert_allclose(robot.limits.position_max[0], np.radians(10), rtol=1e-15)
    np.testing.assert_allclose(robot.limits.speed[0], np.radians(20), rtol=1e-15)
    np.testing.assert_array_equal(robot.limits.position_min, R3.position_min)
    np.testing.assert_array_equal(robot.limits.acceleration, R3.acceleration_max)
    np.testing.assert_allclose(robot.kinematics.position_max[0], np.radians(10), rtol=1e-15)  # the inverse kinematics keeps to them too


def test_the_sims_narrower_limits_are_enforced_by_execute_and_the_stepper(write):
    robot = pl.load_robot(write(NARROW))
    t = np.arange(100) * robot.dt
    slow = robot.home + np.outer(t * np.radians(15), np.eye(6)[0])  # joint 1 at 15 deg/s
    run = robot.execute(slow)
    assert run.n_samples == 100
    fast = robot.home + np.outer(t * np.radians(25), np.eye(6)[0])  # 25 deg/s: within the r3's 3 rad/s, not the file's 20 deg/s
    pl.sim.ManutecR3(dt=0.004).execute(fast)
    with pytest.raises(pl.LimitError, match=r"commands: the speed from sample 0 to 1 on joint 0 is 0\.436332 rad/s, above the limit 0\.349066 rad/s"):
        robot.execute(fast)
    far = robot.home + np.outer(np.linspace(0, np.radians(12), 300), np.eye(6)[0])  # beyond the file's 10 deg
    with pytest.raises(pl.LimitError, match=r"joint 0 is 0\.1\d+ rad, above position_max 0\.174533 rad"):
        robot.execute(far)
    stepper = robot.stepper(robot.home)
    stepper.step(slow[1])
    with pytest.raises(pl.LimitError, match=r"command \(cycle 1\): the speed .* joint 0"):
        stepper.step(slow[1] + np.radians(25) * robot.dt * np.eye(6)[0] * 2)


def test_sim_with_a_home_moves_the_r3s_home(write):
    robot = pl.load_robot(write(edit(NARROW, ("robot", "home", [5, 30, 60, 0, 90, 0]))))
    assert isinstance(robot, pl.sim.ManutecR3) and type(robot) is pl.io.ManutecR3WithHome
    np.testing.assert_allclose(robot.home, np.radians([5, 30, 60, 0, 90, 0]), rtol=1e-15)
    assert repr(robot).startswith("ManutecR3WithHome(dt=4 ms,") and "home=(0.0872665," in repr(robot)
    again = pickle.loads(pickle.dumps(robot))  # what a simulated controller's process receives
    np.testing.assert_array_equal(again.home, robot.home)
    u = pl.training_motion(robot, period=0.016)
    assert robot.execute(u).n_samples == u.shape[0]


def test_sim_with_only_a_tool_offset_is_the_r3_with_that_tool(write):
    description = pl.io.read_robot(write(edit(SIM, ("kinematics", "tool_offset", [0.0, 0.0, 0.1]))))
    robot = description.build()
    np.testing.assert_array_equal(robot.kinematics.tool_offset, [0.0, 0.0, 0.1])
    q = pl.kinematics.MANUTEC_R3_HOME
    np.testing.assert_array_equal(description.kinematics.position(q), robot.kinematics.position(q))


def test_sim_accepts_a_dh_table_of_the_r3_and_refuses_another_arm(write, dh_standin):
    tool = [0.0, 0.0, 0.2]
    robot = pl.load_robot(write(edit(SIM, ("kinematics", "dh", R3_DH_ROWS), ("kinematics", "tool_offset", tool))))
    np.testing.assert_array_equal(robot.kinematics.tool_offset, tool)
    longer = [row[:] for row in R3_DH_ROWS]
    longer[1][0] = 0.66  # a2: 0.65 m on the r3
    path = write(edit(SIM, ("kinematics", "dh", longer)), "other.toml")
    with pytest.raises(
        pl.FormatError, match=r"other\.toml: \[kinematics\]\.dh: with kind = 'sim' it must describe the simulated Manutec r3, but at q = .* its TCP is at"
    ):
        pl.io.read_robot(path)


def test_a_dh_table_reaches_from_dh_with_the_files_tool_and_limits(write, dh_standin):
    table = [row[:] for row in R3_DH_ROWS]
    table[2][0] = 0.2
    description = pl.io.read_robot(write(edit(ISSUE, ("kinematics", "dh", table), ("kinematics", "tool_offset", [0.0, 0.1, 0.3]))))
    (given, options), *_ = dh_standin
    np.testing.assert_array_equal(given, table)
    np.testing.assert_array_equal(options["tool_offset"], [0.0, 0.1, 0.3])
    np.testing.assert_array_equal(options["position_min"], description.limits.position_min)
    robot = description.build()
    assert robot.kinematics is description.kinematics
    np.testing.assert_array_equal(robot.kinematics.a, np.array(table)[:, 0])


def test_a_relative_urdf_is_found_next_to_the_robot_file(write, monkeypatch):
    calls = []

    def from_urdf(path, **options):
        calls.append((path, options))
        if options.get("tip_link") == "nowhere":
            raise ValueError("no link 'nowhere' in the URDF")
        return standin_from_dh(R3_DH_ROWS, tool_offset=options["tool_offset"])

    monkeypatch.setattr(pl.kinematics, "from_urdf", from_urdf, raising=False)
    file = write(edit(ISSUE, ("kinematics", "urdf", "arm.urdf"), ("kinematics", "tip_link", "tool0")), "cell/robots/kr16.toml")
    (file.parent / "arm.urdf").write_text("<robot name='arm'/>")
    pl.io.read_robot(file)
    (path, options), *_ = calls
    assert path == file.parent / "arm.urdf"
    assert options["base_link"] is None and options["tip_link"] == "tool0"
    np.testing.assert_array_equal(options["tool_offset"], [0.0, 0.0, 0.0])
    bad = write(edit(ISSUE, ("kinematics", "urdf", "arm.urdf"), ("kinematics", "tip_link", "nowhere")), "cell/robots/bad.toml")
    with pytest.raises(pl.FormatError, match=r"bad\.toml: \[kinematics\]\.urdf: ValueError: no link 'nowhere' in the URDF"):
        pl.io.read_robot(bad)


@pytest.mark.skipif(not HAS_DH, reason="pl.kinematics.from_dh is not there yet (kinematics branch)")
def test_the_real_from_dh_describes_the_r3_for_a_sim_file(write):
    robot = pl.load_robot(write(edit(SIM, ("kinematics", "dh", R3_DH_ROWS), ("kinematics", "tool_offset", [0.0, 0.0, 0.25]))))
    q = pl.kinematics.MANUTEC_R3_HOME
    np.testing.assert_allclose(robot.kinematics.position(q), pl.kinematics.manutec_r3_kinematics().position(q), atol=1e-12)


@pytest.mark.skipif(not HAS_DH, reason="pl.kinematics.from_dh is not there yet (kinematics branch)")
def test_the_real_from_dh_builds_a_users_arm(write):
    table = [row[:] for row in R3_DH_ROWS]
    table[2][0] = 0.2
    description = pl.io.read_robot(write(edit(ISSUE, ("kinematics", "dh", table), ("kinematics", "tool_offset", [0.0, 0.0, 0.2]))))
    reference = standin_from_dh(table, tool_offset=[0.0, 0.0, 0.2])
    q = np.radians([[0, 10, 20, 30, 40, 50], [-20, -30, 60, 10, -40, 90]])
    p, R = description.kinematics.forward(q)
    p_ref, R_ref = reference.forward(q)
    np.testing.assert_allclose(p, p_ref, atol=1e-12)
    np.testing.assert_allclose(R, R_ref, atol=1e-12)


def r3_urdf(stretch: float = 1.0) -> str:
    """The simulated r3's chain as URDF (joint frames parallel to the world at q = 0, the DH
    flange turned by 180 deg about joint 6's axis); ``stretch`` scales the upper arm."""
    joints = []
    for i, (offset, axis) in enumerate(zip(R3.joint_offsets, R3.joint_axes), start=1):
        xyz = offset * (stretch if i == 3 else 1.0)
        joints.append(
            f'<joint name="joint_{i}" type="revolute"><parent link="{"base_link" if i == 1 else f"link_{i - 1}"}"/><child link="link_{i}"/>'
            f'<origin xyz="{" ".join(map(repr, map(float, xyz)))}" rpy="0 0 0"/><axis xyz="{" ".join(map(repr, map(float, axis)))}"/>'
            '<limit lower="-3" upper="3" effort="100" velocity="3"/></joint>'
        )
    links = "".join(f'<link name="{name}"/>' for name in ["base_link", *(f"link_{i}" for i in range(1, 7)), "flange"])
    flange = '<joint name="flange_joint" type="fixed"><parent link="link_6"/><child link="flange"/><origin xyz="0 0 0" rpy="0 0 3.141592653589793"/></joint>'
    return f'<?xml version="1.0"?><robot name="r3">{links}{"".join(joints)}{flange}</robot>'


@pytest.mark.skipif(not HAS_URDF, reason="pl.kinematics.from_urdf is not there yet (kinematics branch)")
def test_the_real_from_urdf_of_the_r3_is_accepted_for_a_sim_file_and_another_arm_is_not(write):
    file = write(edit(SIM, ("kinematics", "urdf", "r3.urdf"), ("kinematics", "tip_link", "flange"), ("kinematics", "tool_offset", [0.0, 0.0, 0.25])))
    (file.parent / "r3.urdf").write_text(r3_urdf())
    robot = pl.load_robot(file)
    np.testing.assert_array_equal(robot.kinematics.tool_offset, [0.0, 0.0, 0.25])
    (file.parent / "r3.urdf").write_text(r3_urdf(stretch=1.1))
    with pytest.raises(pl.FormatError, match=r"robot\.toml: \[kinematics\]\.urdf: with kind = 'sim' it must describe the simulated Manutec r3"):
        pl.io.read_robot(file)


@pytest.mark.skipif(not HAS_URDF, reason="pl.kinematics.from_urdf is not there yet (kinematics branch)")
def test_the_real_from_urdf_reads_a_missing_link_as_a_bad_file(write):
    file = write(edit(ISSUE, ("kinematics", "urdf", "arm.urdf"), ("kinematics", "tip_link", "nowhere")))
    (file.parent / "arm.urdf").write_text("<robot name='arm'><link name='base'/></robot>")
    with pytest.raises(pl.FormatError, match=r"robot\.toml: \[kinematics\]\.urdf: "):
        pl.io.read_robot(file)


def test_load_robot_is_a_top_level_name():
    assert pl.load_robot is pl.io.load_robot and "load_robot" in dir(pl) and "io" in dir(pl)


def test_a_description_made_in_python_is_checked_like_a_file():
    limits = pl.JointLimits(R3.position_min, R3.position_max, R3.speed_max * 2, R3.acceleration_max)
    with pytest.raises(ValueError, match=r"^limits\.speed: joint 1 is 6 rad/s \(343\.775 deg/s\), above the simulated r3's 3 rad/s"):
        RobotDescription(name="x", joints=6, dt=0.004, limits=limits, kind="sim")
    with pytest.raises(ValueError, match=r"^dt: RSI runs every 4 ms"):
        RobotDescription(name="x", joints=6, dt=0.008, limits=limits, kind="rsi")
    with pytest.raises(TypeError, match=r"limits: expected a pathlearn\.JointLimits, got tuple"):
        RobotDescription(name="x", joints=6, dt=0.004, limits=(1, 2), kind="rsi")
    ok = RobotDescription(name="x", joints=6, dt=0.012, limits=limits, kind="rsi", port=0)
    assert ok.build().port == 0 and ok.sensor_type == "ImFree"


# ---------------------------------------------------------------------------------- bad files
DEG = "deg"
BAD = [
    ("not TOML", "[robot\njoints = 6", r"not a valid TOML file \(.*line 1"),
    (
        "unknown section",
        edit(ISSUE, ("robto", None, {"joints": 6})),
        r"\[robto\]: unknown section .*; a robot file has \[robot\], \[limits\], \[kinematics\], \[connection\]",
    ),
    ("a key outside the sections", edit(ISSUE, ("joints", None, 6)), r"\[joints\]: unknown section \(or a key outside any section\)"),
    (
        "unknown key",
        edit(ISSUE, ("limits", "sped", [1] * 6)),
        r"\[limits\]\.sped: unknown key; \[limits\] takes position_min, position_max, speed, acceleration",
    ),
    ("unknown robot key", edit(ISSUE, ("robot", "payload", 3)), r"\[robot\]\.payload: unknown key; \[robot\] takes name, joints, dt, units, home, resolution"),
    (
        "unknown connection key",
        edit(ISSUE, ("connection", "timeout", 1)),
        r"\[connection\]\.timeout: unknown key; \[connection\] takes kind, port, host, sensor_type",
    ),
    ("robot not a section", edit(ISSUE, ("robot", None, 5)), r"\[robot\]: expected a section \(table\) \[robot\], got an integer 5"),
    ("no robot section", edit(ISSUE, ("robot", None, ...)), r"\[robot\]: missing; expected a \[robot\] section with name, joints, dt"),
    ("no connection section", edit(ISSUE, ("connection", None, ...)), r"\[connection\]: missing; expected a \[connection\] section"),
    ("no joints", edit(ISSUE, ("robot", "joints", ...)), r"\[robot\]\.joints: missing \(required\)"),
    ("no dt", edit(ISSUE, ("robot", "dt", ...)), r"\[robot\]\.dt: missing \(required\)"),
    ("no kind", edit(ISSUE, ("connection", "kind", ...)), r"\[connection\]\.kind: missing \(required\)"),
    ("joints a string", edit(ISSUE, ("robot", "joints", "6")), r"\[robot\]\.joints: expected an integer >= 1, got a string '6'"),
    ("joints a float", edit(ISSUE, ("robot", "joints", 6.0)), r"\[robot\]\.joints: expected an integer >= 1, got a number 6\.0"),
    ("joints zero", edit(ISSUE, ("robot", "joints", 0)), r"\[robot\]\.joints: expected an integer >= 1, got an integer 0"),
    ("dt negative", edit(ISSUE, ("robot", "dt", -0.004)), r"\[robot\]\.dt: expected a positive number \(s\), got a number -0\.004"),
    ("dt a boolean", edit(ISSUE, ("robot", "dt", True)), r"\[robot\]\.dt: expected a positive number \(s\), got a boolean True"),
    ("name empty", edit(ISSUE, ("robot", "name", " ")), r"\[robot\]\.name: expected a non-empty string, got a string ' '"),
    ("units unknown", edit(ISSUE, ("robot", "units", "degrees")), r"\[robot\]\.units: expected one of 'deg', 'rad', got a string 'degrees'"),
    ("units missing", edit(ISSUE, ("robot", "units", ...)), r"\[robot\]\.units: missing; expected 'deg' or 'rad', the units of \[limits\]"),
    ("units missing for home", edit(SIM, ("robot", "home", [0] * 6)), r"\[robot\]\.units: missing; expected 'deg' or 'rad', the units of \[robot\]\.home"),
    ("kind unknown", edit(ISSUE, ("connection", "kind", "ros")), r"\[connection\]\.kind: expected one of 'sim', 'rsi', 'egm', got a string 'ros'"),
    (
        "limits missing for rsi",
        edit(ISSUE, ("limits", None, ...)),
        r"\[limits\]: missing; kind = 'rsi' needs position_min, position_max, speed and acceleration \(deg\)",
    ),
    (
        "a limit missing for egm",
        edit(ISSUE, ("connection", "kind", "egm"), ("limits", "acceleration", ...)),
        r"\[limits\]\.acceleration: missing; kind = 'egm' needs all of",
    ),
    ("limit of the wrong length", edit(ISSUE, ("limits", "speed", [156] * 5)), r"\[limits\]\.speed: expected 6 numbers \(deg/s\), one per joint, got 5 values"),
    (
        "limit not a list",
        edit(ISSUE, ("limits", "acceleration", 600)),
        r"\[limits\]\.acceleration: expected 6 numbers \(deg/s²\), one per joint, got an integer 600",
    ),
    (
        "limit with a string",
        edit(ISSUE, ("limits", "speed", [156, 156, "fast", 330, 330, 615])),
        r"\[limits\]\.speed: expected 6 numbers \(deg/s\), one per joint, but joint 3 is a string 'fast'",
    ),
    (
        "limit not finite",
        edit(ISSUE, ("limits", "position_max", [170, 45, 156, 185, 120, float("inf")])),
        r"\[limits\]\.position_max: joint 6 is inf, expected a finite number \(deg\)",
    ),
    ("speed zero", edit(ISSUE, ("limits", "speed", [156, 0, 156, 330, 330, 615])), r"\[limits\]\.speed: joint 2 is 0 deg/s, expected a positive limit"),
    (
        "max below min",
        edit(ISSUE, ("limits", "position_max", [170, -190, 156, 185, 120, 350])),
        r"\[limits\]\.position_max: joint 2 is -190 deg, expected above position_min \(-190 deg\)",
    ),
    ("home of the wrong length", edit(ISSUE, ("robot", "home", [0, 0])), r"\[robot\]\.home: expected 6 numbers \(deg\), one per joint, got 2 values"),
    (
        "home outside the limits",
        edit(ISSUE, ("robot", "home", [0, 50, 90, 0, 0, 0])),
        r"\[robot\]\.home: joint 2 is 0\.872665 rad \(50 deg\), outside the position limits \[.*\(-190 deg\), .*\(45 deg\)\]",
    ),
    ("resolution negative", edit(ISSUE, ("robot", "resolution", -1e-5)), r"\[robot\]\.resolution: joint 1 is -1e-05 rad, expected a resolution >= 0"),
    (
        "resolution a string",
        edit(ISSUE, ("robot", "resolution", "fine")),
        r"\[robot\]\.resolution: expected 6 numbers \(rad\), one per joint, or one number for all, got a string 'fine'",
    ),
    ("port too large", edit(ISSUE, ("connection", "port", 70000)), r"\[connection\]\.port: expected an integer 0\.\.65535, got an integer 70000"),
    ("port a string", edit(ISSUE, ("connection", "port", "49152")), r"\[connection\]\.port: expected an integer 0\.\.65535, got a string '49152'"),
    ("host empty", edit(ISSUE, ("connection", "host", "")), r"\[connection\]\.host: expected a non-empty string, got a string ''"),
    (
        "sensor type for egm",
        edit(ISSUE, ("connection", "kind", "egm"), ("connection", "sensor_type", "ImFree")),
        r"\[connection\]\.sensor_type: only for kind = 'rsi'",
    ),
    (
        "sensor type not a name",
        edit(ISSUE, ("connection", "sensor_type", "Im Free")),
        r"\[connection\]\.sensor_type: expected a name of letters, digits and underscores, got 'Im Free'",
    ),
    ("rsi at 8 ms", edit(ISSUE, ("robot", "dt", 0.008)), r"\[robot\]\.dt: RSI runs every 4 ms \(#IPO_FAST\) or 12 ms \(#IPO\)"),
    (
        "rsi with 7 joints",
        edit(ISSUE, ("robot", "joints", 7), *((("limits", k, v + [v[-1]]) for k, v in ISSUE["limits"].items()))),
        r"\[limits\]: RSI corrects six axes A1-A6, expected JointLimits of 6 joints, got 7",
    ),
    ("egm at 5 ms", edit(ISSUE, ("connection", "kind", "egm"), ("robot", "dt", 0.005)), r"\[robot\]\.dt: EGM samples every multiple of 4 ms"),
    ("sim at 4.5 ms", edit(SIM, ("robot", "dt", 0.0045)), r"\[robot\]\.dt: kind = 'sim': expected a positive whole multiple of the servo period 0\.001 s"),
    ("sim with 7 joints", edit(SIM, ("robot", "joints", 7)), r"\[robot\]\.joints: kind = 'sim' simulates the six-axis Manutec r3, expected 6, got 7"),
    (
        "sim with a resolution",
        edit(SIM, ("robot", "resolution", 1e-5)),
        r"\[robot\]\.resolution: kind = 'sim': the simulated r3's resolution is that of its encoders",
    ),
    ("sim with sensor type", edit(SIM, ("connection", "sensor_type", "ImFree")), r"\[connection\]\.sensor_type: only for kind = 'rsi'"),
    (
        "sim wider than the r3 (the issue's limits)",
        edit(ISSUE, ("connection", "kind", "sim")),
        r"\[limits\]\.position_min: joint 2 is -3\.31613 rad \(-190 deg\), below the simulated r3's -2\.35619 rad \(-135 deg\); kind = 'sim' may narrow",
    ),
    (
        "sim faster than the r3",
        edit(SIM, ("robot", "units", "rad"), ("limits", "speed", [3, 1.5, 5, 3.1, 3.2, 4.1])),
        r"\[limits\]\.speed: joint 5 is 3\.2 rad/s \(183\.346 deg/s\), above the simulated r3's 3\.1 rad/s",
    ),
    (
        "sim acceleration above the r3's",
        edit(SIM, ("robot", "units", "rad"), ("limits", "acceleration", [15, 15, 16, 60, 60, 60])),
        r"\[limits\]\.acceleration: joint 3 is 16 rad/s² .* above the simulated r3's 15 rad/s²",
    ),
    (
        "sim home outside narrower limits",
        edit(NARROW, ("robot", "home", [20, 30, 60, 0, 90, 0])),
        r"\[robot\]\.home: joint 1 is .* \(20 deg\), outside the position limits",
    ),
    (
        "kinematics urdf and dh",
        edit(ISSUE, ("kinematics", "urdf", "a.urdf"), ("kinematics", "dh", R3_DH_ROWS)),
        r"\[kinematics\]: expected urdf or dh, got both",
    ),
    (
        "kinematics without either",
        edit(ISSUE, ("kinematics", "tool_offset", [0, 0, 0.1])),
        r"\[kinematics\]: expected urdf = \"file\.urdf\" or dh = \[\[a, alpha, d, theta_offset\], \.\.\.\]",
    ),
    (
        "kinematics urdf missing",
        edit(ISSUE, ("kinematics", "urdf", "my-kr16.urdf")),
        r"\[kinematics\]\.urdf: no such file '.*my-kr16\.urdf' \(a relative path is taken from the robot file's folder\)",
    ),
    ("kinematics urdf not a string", edit(ISSUE, ("kinematics", "urdf", 3)), r"\[kinematics\]\.urdf: expected a non-empty string, got an integer 3"),
    (
        "kinematics link without urdf",
        edit(ISSUE, ("kinematics", "dh", R3_DH_ROWS), ("kinematics", "tip_link", "tool0")),
        r"\[kinematics\]\.tip_link: only with urdf",
    ),
    (
        "kinematics dh rows",
        edit(ISSUE, ("kinematics", "dh", R3_DH_ROWS[:5])),
        r"\[kinematics\]\.dh: expected 6 rows \[a, alpha, d, theta_offset\] \(m, rad, m, rad; classical DH\), one per joint, got 5 rows",
    ),
    (
        "kinematics dh row",
        edit(ISSUE, ("kinematics", "dh", [R3_DH_ROWS[0], [0.65, 0.0, 0.0]] + R3_DH_ROWS[2:])),
        r"\[kinematics\]\.dh: row 2 \(joint 2\) is an array \[0\.65, 0\.0, 0\.0\], expected \[a, alpha, d, theta_offset\]",
    ),
    (
        "kinematics tool offset",
        edit(ISSUE, ("kinematics", "dh", R3_DH_ROWS), ("kinematics", "tool_offset", [0, 0.2])),
        r"\[kinematics\]\.tool_offset: expected 3 numbers \(m\), one per coordinate, got 2 values",
    ),
    (
        "kinematics unknown key",
        edit(ISSUE, ("kinematics", "tcp", [0, 0, 0.2])),
        r"\[kinematics\]\.tcp: unknown key; \[kinematics\] takes urdf, base_link, tip_link, dh, tool_offset",
    ),
]


@pytest.mark.parametrize(("sections", "match"), [c[1:] for c in BAD], ids=[c[0] for c in BAD])
def test_a_bad_robot_file_names_the_file_and_the_key(write, sections, match):
    path = write(sections)
    before = path.read_bytes()
    with pytest.raises(pl.FormatError, match=match) as info:
        pl.io.read_robot(path)
    assert str(info.value).startswith(f"{path}: "), "the error names the file first"
    assert path.read_bytes() == before


def test_a_missing_robot_file_is_file_not_found(tmp_path):
    with pytest.raises(FileNotFoundError, match=r"path: no such file: '.*nope\.toml'"):
        pl.load_robot(tmp_path / "nope.toml")
    with pytest.raises(TypeError, match=r"path: expected a file name \(str or path\), got dict"):
        pl.io.read_robot({"robot": {}})


def test_the_bad_file_ids_are_unique():
    ids = [c[0] for c in BAD]
    assert len(ids) == len(set(ids)) and all(re.compile(c[2]) for c in BAD)


def test_a_urdf_without_yourdfpy_names_the_file_and_the_key(tmp_path, without):
    (tmp_path / "arm.urdf").write_text("<robot name='arm'/>\n")
    robot_file = tmp_path / "arm.toml"
    robot_file.write_text('[robot]\njoints = 6\ndt = 0.004\n[kinematics]\nurdf = "arm.urdf"\n[connection]\nkind = "sim"\n')
    without("yourdfpy")
    with pytest.raises(ImportError, match=rf'^{robot_file}: \[kinematics\].urdf: reading a URDF needs the parser yourdfpy: pip install "pathlearn\[urdf\]"'):
        pl.io.read_robot(robot_file)
