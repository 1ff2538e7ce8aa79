import numpy as np
import pytest

import pathlearn as pl
from pathlearn.errors import LimitError, NonFiniteError, ShapeError


@pytest.fixture
def limits():
    return pl.JointLimits(position_min=[-1.0, -2.0], position_max=[1.0, 2.0], speed=[1.0, 2.0], acceleration=[10.0, 20.0])


def test_limits_accept_a_feasible_motion(limits):
    t = np.arange(200) * 0.01
    u = np.column_stack([0.5 * np.sin(t), np.sin(t)])
    out = limits.check(u, 0.01)
    np.testing.assert_array_equal(out, u)
    assert out is not u


@pytest.mark.parametrize(
    "edit, match, where",
    [
        (lambda u: u.__setitem__((5, 1), 2.5), "commands: sample 5, joint 1 is 2.5 rad, above position_max 2 rad", (5, 1)),
        (lambda u: u.__setitem__((7, 0), -1.2), "commands: sample 7, joint 0 is -1.2 rad, below position_min -1 rad", (7, 0)),
        (
            lambda u: u.__setitem__(slice(10, None), u[10:] + [0.02, 0.0]),
            "the speed from sample 9 to 10 on joint 0 is 2 rad/s, above the limit 1 rad/s",
            (10, 0),
        ),
    ],
)
def test_limit_violations_name_sample_and_joint(limits, edit, match, where):
    u = np.zeros((30, 2))
    edit(u)
    with pytest.raises(LimitError, match=match) as error:
        limits.check(u, 0.01)
    assert (error.value.sample, error.value.joint) == where


def test_acceleration_violation_names_samples_and_joint(limits):
    u = np.zeros((30, 2))
    u[10:, 1] = 0.004 * np.arange(1, 21)  # speed jumps from 0 to 0.4 rad/s: 40 rad/s²
    with pytest.raises(LimitError, match="the acceleration from sample 8 to 10 on joint 1 is 40 rad/s², above the limit 20 rad/s²") as error:
        limits.check(u, 0.01)
    assert (error.value.sample, error.value.joint) == (10, 1)
    u = np.zeros((30, 2))
    u[1:, 0] = 0.002  # from rest at u[0]: 20 rad/s² into sample 1, above joint 0's 10
    with pytest.raises(LimitError, match="the acceleration from rest at sample 0 to sample 1 on joint 0") as error:
        limits.check(u, 0.01, from_rest=True)
    assert (error.value.sample, error.value.joint) == (1, 0)
    assert LimitError("elsewhere").sample is None


def test_commands_shape_and_finiteness(limits):
    with pytest.raises(ShapeError, match=r"commands: expected 2 joints \(columns\), got shape \(4, 3\)"):
        limits.check(np.zeros((4, 3)), 0.01)
    with pytest.raises(ShapeError, match="commands: expected a 2-D array"):
        limits.check(np.zeros(4), 0.01)
    u = np.zeros((4, 2))
    u[2, 1] = np.inf
    with pytest.raises(NonFiniteError, match="commands: sample 2, joint 1 is inf"):
        limits.check(u, 0.01)
    with pytest.raises(ValueError, match="dt: expected a finite number > 0"):
        limits.check(np.zeros((4, 2)), 0.0)


def test_limits_validate_themselves():
    with pytest.raises(ValueError, match="position_max: joint 1 has position_max"):
        pl.JointLimits(position_min=[0, 1], position_max=[1, 1], speed=[1, 1], acceleration=[1, 1])
    with pytest.raises(ValueError, match="speed: expected positive limits"):
        pl.JointLimits(position_min=[0, 0], position_max=[1, 1], speed=[1, 0], acceleration=[1, 1])
    with pytest.raises(ShapeError, match="acceleration: expected 2 values, got 3"):
        pl.JointLimits(position_min=[0, 0], position_max=[1, 1], speed=[1, 1], acceleration=[1, 1, 1])


def test_run_holds_read_only_copies():
    u = np.zeros((3, 2))
    run = pl.Run(dt=0.008, command=u, measured=u + 1, true=None)
    u[0, 0] = 5.0
    assert run.command[0, 0] == 0.0
    with pytest.raises(ValueError):
        run.command[0, 0] = 1.0
    assert run.n_samples == 3 and run.n_joints == 2
    np.testing.assert_allclose(run.time, [0, 0.008, 0.016])
    with pytest.raises(ShapeError, match="measured: expected shape"):
        pl.Run(dt=0.008, command=u, measured=u[:2])
    with pytest.raises(ShapeError, match="true: expected shape"):
        pl.Run(dt=0.008, command=u, measured=u, true=u[:1])


def test_violations_marks_the_samples_check_complains_about(limits):
    u = np.zeros((30, 2))
    u[10:, 1] = 0.004 * np.arange(1, 21)  # acceleration 40 rad/s² over samples 8-10 of joint 1
    bad = limits.violations(u, 0.01)
    np.testing.assert_array_equal(np.argwhere(bad), [[8, 1], [9, 1], [10, 1]])
    assert not limits.violations(np.zeros((30, 2)), 0.01).any()
