"""``pathlearn fit``: paths and their learned commands give the filter pl.Feedforward.fit gives."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import pathlearn as pl

from .conftest import in_degrees
from .test_apply import DT, rsi_robot_file, write_path


@pytest.fixture(scope="module")
def learned(tmp_path_factory):
    """A model identified on the sim at 16 ms, two paths and the commands learned for them (files and arrays)."""
    folder = tmp_path_factory.mktemp("fit")
    robot = pl.sim.ManutecR3(dt=DT)
    run = robot.execute(pl.training_motion(robot, period=0.016))
    model = pl.identify(run.command, run.measured, period=0.016)
    model_file = model.save(folder / "model.npz")
    pairs, paths, commands = [], [], []
    for i, amplitude in enumerate((0.3, 0.2)):
        path_file, q = write_path(folder / f"path{i}.csv", DT, amplitude=amplitude)
        result = pl.learn_path(robot, pl.TimeSeries(q, DT), model, iterations=2, progress=False)
        # the first pair as pathlearn learn writes it, the second as a command table from elsewhere
        learned_file = result.save(folder / "learned0.npz") if i == 0 else pl.io.write_commands(folder / "learned1.csv", result.commands, DT)
        pairs += [path_file, learned_file]
        paths.append(q)
        commands.append(result.commands)
    return model, model_file, pairs, paths, commands


def test_the_filter_is_the_one_of_feedforward_fit(cli, learned, robot_file, tmp_path):
    model, model_file, pairs, paths, commands = learned
    code, out, _ = cli("fit", *pairs, "--model", model_file, "--robot", robot_file, "-o", tmp_path / "ff", "--n-w", "5")
    assert code == 0 and "fitted 6 joints, 5 taps each, on 2 paths" in out
    ff = pl.Feedforward.load(tmp_path / "ff.npz")
    expected = pl.Feedforward(n_w=5).fit([pl.TimeSeries(q, DT) for q in paths], commands, model=model)
    np.testing.assert_array_equal(ff.r_, expected.r_)
    assert ff.n_t_ == expected.n_t_ and ff.stride_ == expected.stride_ and ff.command_dt_ == DT


def test_a_learned_file_may_be_named_without_npz(cli, learned, tmp_path):
    _, model_file, pairs, _, _ = learned
    stem = str(pairs[1]).removesuffix(".npz")
    assert cli("fit", pairs[0], stem, "--model", str(model_file).removesuffix(".npz"), "-o", tmp_path / "a.npz")[0] == 0
    assert cli("fit", *pairs[:2], "--model", model_file, "-o", tmp_path / "b.npz")[0] == 0
    assert pl.Feedforward.load(tmp_path / "a.npz").r_.tolist() == pl.Feedforward.load(tmp_path / "b.npz").r_.tolist()


def test_degrees_in_degrees_give_the_same_filter(cli, learned, tmp_path):
    _, model_file, pairs, _, _ = learned
    assert cli("fit", *pairs, "--model", model_file, "-o", tmp_path / "rad.npz")[0] == 0
    in_deg = [in_degrees(Path(p), tmp_path / f"deg{i}.csv") if i != 1 else p for i, p in enumerate(pairs)]  # the LearnResult stays in rad
    assert cli("fit", *in_deg, "--model", model_file, "-o", tmp_path / "deg.npz", "--degrees")[0] == 0
    np.testing.assert_allclose(pl.Feedforward.load(tmp_path / "deg.npz").r_, pl.Feedforward.load(tmp_path / "rad.npz").r_, rtol=1e-6, atol=1e-9)


def test_a_learned_file_must_belong_to_its_path(refused, learned, tmp_path):
    _, model_file, pairs, paths, _ = learned
    out = tmp_path / "ff.npz"
    other = pairs[2]  # the second path (another amplitude), given with the first path's result
    err = refused("fit", other, pairs[1], "--model", model_file, "-o", out)
    assert err.startswith(
        f"pathlearn: error: {pairs[1]}: learned another path than {other}: the path it learned (its first run's commands) differs from it by up to "
    )
    assert "rad (time " in err and ", joint " in err and err.endswith("give each path with what was learned for it\n")
    degrees = in_degrees(Path(pairs[0]), tmp_path / "deg.csv")
    err = refused("fit", degrees, pairs[1], "--model", model_file, "-o", out)
    assert err.endswith(f"; in degrees {degrees} would be that path: if it is in degrees, use --degrees\n")
    assert not out.exists()


def test_bad_numbers_name_their_flags(refused, learned, tmp_path):
    _, model_file, pairs, _, _ = learned
    out = tmp_path / "ff.npz"
    assert refused("fit", *pairs[:2], "--model", model_file, "-o", out, "--n-w", "0") == "pathlearn: error: --n-w: expected an integer >= 1, got 0\n"
    assert (
        refused("fit", *pairs[:2], "--model", model_file, "-o", out, "--prior-std", "nan")
        == "pathlearn: error: --prior-std: expected a finite number > 0, got nan\n"
    )


def test_fit_then_apply(cli, learned, robot_file, tmp_path):
    _, model_file, pairs, _, _ = learned
    assert cli("fit", *pairs[:2], "--model", model_file, "-o", tmp_path / "ff.npz")[0] == 0
    new, _ = write_path(tmp_path / "new.csv", DT, amplitude=0.25)
    assert cli("apply", new, "--ff", tmp_path / "ff.npz", "--robot", robot_file, "-o", tmp_path / "c.csv")[0] == 0


def test_bad_inputs_are_one_line_errors(refused, learned, tmp_path):
    _, model_file, pairs, _, _ = learned
    out = tmp_path / "ff.npz"
    assert "expected pairs PATH LEARNED, got 3 file names" in refused("fit", *pairs[:3], "--model", model_file, "-o", out)
    assert "--model: no such file" in refused("fit", *pairs[:2], "--model", tmp_path / "none.npz", "-o", out)
    assert "learned: no such file" in refused("fit", pairs[0], tmp_path / "none.csv", "--model", model_file, "-o", out)
    assert "learned: no such file" in refused("fit", pairs[0], tmp_path / "none.npz", "--model", model_file, "-o", out)
    (tmp_path / "model-as-learned.npz").write_bytes(Path(model_file).read_bytes())
    assert "expected a pathlearn.LearnResult file" in refused("fit", pairs[0], tmp_path / "model-as-learned.npz", "--model", model_file, "-o", out)
    other = pl.learn_path(
        pl.sim.ManutecR3(dt=2 * DT),
        pl.TimeSeries(learned[3][0][::2], 2 * DT),
        pl.JointModels.load(model_file).__class__(dt=0.016, command_dt=0.016, n_t=(1,) * 6, g=([1.0],) * 6, g0=[0.0] * 6, noise_std=[1e-5] * 6),
        iterations=1,
        progress=False,
    ).save(tmp_path / "at16.npz")
    assert f"at16.npz: learned with commands every 16 ms, the model's command period is 8 ms ({model_file})" in refused(
        "fit", pairs[0], other, "--model", model_file, "-o", out
    )
    short = pl.io.write_commands(tmp_path / "short.csv", learned[4][0][:100], DT)
    assert "short.csv: (100, 6) commands (rows, joints), expected (251, 6) like" in refused("fit", pairs[0], short, "--model", model_file, "-o", out)
    slow = pl.io.write_commands(tmp_path / "slow.csv", learned[4][0][::2], 2 * DT)
    assert f"slow.csv: commands every 16 ms, the model's command period is 8 ms ({model_file}); commands are sent as they are" in refused(
        "fit", pairs[0], slow, "--model", model_file, "-o", out
    )
    fast = tmp_path / "fast.toml"
    fast.write_text('[robot]\njoints = 6\ndt = 0.004\n[connection]\nkind = "sim"\n')
    assert "the robot's period is 4 ms" in refused("fit", *pairs[:2], "--model", model_file, "--robot", fast, "-o", out)
    out.write_bytes(b"mine")
    assert "exists; use --force" in refused("fit", *pairs[:2], "--model", model_file, "-o", out)
    assert out.read_bytes() == b"mine"


def test_a_robot_with_a_home_and_no_kinematics_checks_the_limits(cli, refused, learned, tmp_path):
    _, model_file, pairs, _, _ = learned
    model = pl.JointModels.load(model_file)
    at4 = pl.JointModels(dt=0.016, command_dt=0.004, n_t=model.n_t, g=model.g, g0=model.g0, noise_std=model.noise_std).save(tmp_path / "m4.npz")
    robot_file = rsi_robot_file(tmp_path / "kr.toml", home=pl.sim.ManutecR3().home.tolist())
    path, q = write_path(tmp_path / "p.csv", 0.004)
    commands = pl.io.write_commands(tmp_path / "c.csv", q, 0.004)
    code, _, err = cli("fit", path, commands, "--model", at4, "--robot", robot_file, "-o", tmp_path / "ff.npz")
    assert code == 0, err
    far, _ = write_path(tmp_path / "far.csv", 0.004, amplitude=3.0)
    assert f"{far}: the path: joint 5 (column q_5) at time " in refused("fit", far, commands, "--model", at4, "--robot", robot_file, "-o", tmp_path / "f2.npz")


def test_help_ends_with_an_example(help_text):
    lines = help_text("fit").rstrip().splitlines()
    assert lines[-2] == "example:" and lines[-1] == "  pathlearn fit path.csv learned.npz --model model.npz --robot robot.toml -o ff.npz"


def test_commands_learned_from_a_sensor_give_the_filter_its_static_term(cli, refused, learned, robot_file, tmp_path):
    model, model_file, pairs, paths, _ = learned
    robot = pl.sim.ManutecR3(dt=DT)
    tracker = pl.sim.LaserTracker(robot.kinematics, seed=5, clock_offset=3.0)
    sensed = pl.learn_path(robot, pl.TimeSeries(paths[0], DT), model, iterations=2, progress=False, sensor=tracker)
    sensed_file = sensed.save(tmp_path / "sensed.npz")
    code, out, err = cli("fit", pairs[0], sensed_file, "--model", model_file, "--robot", robot_file, "-o", tmp_path / "ff.npz")
    assert code == 0, err
    assert "and a static term (gravity through the gears: learned from a sensor)" in out
    ff = pl.Feedforward.load(tmp_path / "ff.npz")
    expected = pl.Feedforward(n_w=7).fit([paths[0]], [sensed], model=model, kinematics=robot.kinematics)
    assert ff.static_ == "gravity"
    np.testing.assert_array_equal(ff.r_g_, expected.r_g_)
    err = refused("fit", pairs[0], sensed_file, "--model", model_file, "-o", tmp_path / "ff2.npz")
    assert "--robot: the commands were learned from a sensor" in err
