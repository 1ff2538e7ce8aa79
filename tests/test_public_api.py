"""The public API of DESIGN.md, end to end on the simulated robot, exactly as users write it."""

import warnings

import numpy as np

import pathlearn as pl


def test_design_md_workflow():
    robot = pl.sim.ManutecR3(payload=15.0, seed=0)
    assert isinstance(robot, pl.PositionControlledRobot)
    q0 = robot.home
    x, y, z = robot.kinematics.position(q0)
    path = pl.paths.circle(center=(x, y + 0.1, z), radius=0.1, plane="horizontal", speed=0.375)
    q_des = pl.paths.to_joints(path, robot.kinematics)
    assert q_des.shape == (path.n_samples, 6)

    run = robot.execute(pl.training_motion(robot))
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # at 8 ms the slow joints need more than 20 taps: identify chose 16 ms
        model = pl.identify(run.command, run.measured, dt=run.dt)
    assert model.dt == 2 * robot.dt
    learned = pl.learn_path(robot, q_des, model, iterations=3, progress=False)
    assert learned.commands.shape == q_des.shape and len(learned.history) == len(learned.runs)

    ff = pl.Feedforward(n_w=7).fit(q_des, learned.commands, model=model)
    u = ff.apply(q_des)
    stream = ff.stream()
    streamed = np.concatenate([stream.process(q_des[:100]), stream.process(q_des[100:]), stream.flush()])
    np.testing.assert_array_equal(streamed, u)

    before = pl.metrics.path_errors(robot.kinematics, q_des, learned.runs[0].measured)
    after = pl.metrics.path_errors(robot.kinematics, q_des, learned.best_run.measured)
    assert after.pose_mean < before.pose_mean / 10
    assert set(before.table()) >= {"pose_mm", "path_mm", "trailing_mm"}


def test_every_subpackage_loads_on_first_use_in_a_fresh_interpreter():
    import subprocess
    import sys

    names = ["learning.within_limits", "identification.identify", "feedforward.Feedforward", "paths.resample", "TimeSeries", "PeriodError", "FormatError"]
    code = "import pathlearn as pl\n" + "\n".join(f"pl.{name}" for name in names)
    subprocess.run([sys.executable, "-c", code], check=True)
