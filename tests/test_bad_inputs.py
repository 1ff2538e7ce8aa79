"""The bad-input sweep: every public entry point, given something wrong, raises the right
exception with a message that names the argument (and the sample, joint or tap where there
are some), and leaves every input as it was.

One row per case: ``(id, make, exception, match)``; ``make()`` returns ``(function, args,
kwargs)``. Command-line cases call ``pathlearn.cli.main`` and turn exit code 2 into ``CliError``
carrying what was printed on stderr; their files are in the sweep's folder (``f(name)``, written
once per module by ``cli_files``), and a case that changes, adds or removes any file there fails.
"""

from __future__ import annotations

import contextlib
import copy
import io
import re
from pathlib import Path

import numpy as np
import pytest

import pathlearn as pl
from pathlearn.cli import main

N = 40  # samples of the small series below


class CliError(Exception):
    """``pathlearn`` exited with code 2; the message is its stderr."""


def cli(*argv):
    def run():
        before = _files()
        err = io.StringIO()
        with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
            try:
                code = main(list(argv))
            except SystemExit as exc:  # argparse
                code = exc.code
        after = _files()
        if after != before:
            changed = sorted(name for name in before.keys() | after.keys() if before.get(name) != after.get(name))
            raise AssertionError(f"exit code {code}: the files {changed} were changed, added or removed; stderr {err.getvalue()!r}")
        if code == 2:
            if len(err.getvalue().splitlines()) != 1 and not err.getvalue().startswith("usage:"):  # argparse's own errors follow its usage
                raise AssertionError(f"expected one line on stderr, got {err.getvalue()!r}")
            raise CliError(err.getvalue())
        raise AssertionError(f"exit code {code}, stderr {err.getvalue()!r}")

    return run, (), {}


#: The sweep's folder of command-line input files (set by the ``cli_files`` fixture).
SWEEP: dict[str, Path] = {}


def f(name: str) -> str:
    """A file (or a name for one) in the sweep's folder of command-line inputs."""
    return str(SWEEP["folder"] / name)


def named(name: str) -> str:
    """A pattern for a message that starts with the file ``name`` of the sweep's folder."""
    return re.escape(name) + ": "


def _files() -> dict[str, bytes]:
    """Every file under the sweep's folder and its bytes (empty before the fixture ran)."""
    folder = SWEEP.get("folder")
    return {} if folder is None else {str(p.relative_to(folder)): p.read_bytes() for p in sorted(folder.rglob("*")) if p.is_file()}


def call(fn, *args, **kwargs):
    return fn, args, kwargs


# ---------------------------------------------------------------- small, valid building blocks
def limits2():
    return pl.JointLimits([-1.0, -1.0], [1.0, 1.0], [10.0, 10.0], [1000.0, 1000.0])


def plant(**kwargs):
    return pl.sim.LinearPlant([[0.5, 0.5], [0.2, 0.8]], n_t=1, **kwargs)


def q2(n=N, dt=None):
    t = np.arange(n) * 0.008
    q = np.column_stack([0.1 * np.sin(t), 0.1 * np.cos(t)])
    return q if dt is None else pl.TimeSeries(q, dt)


def model2():
    return pl.JointModels(dt=0.008, command_dt=0.008, n_t=(1, 1), g=([0.5, 0.5], [0.2, 0.8]), g0=[0.0, 0.0], noise_std=[1e-5, 1e-5])


def ff2():
    return pl.Feedforward.from_coefficients(np.full((2, 3), 0.1), n_t=(1, 1), command_dt=0.008)


def r3():
    return pl.sim.ManutecR3()


def kin():
    return pl.kinematics.manutec_r3_kinematics()


def home_cmds(n=N):
    return np.tile(pl.kinematics.MANUTEC_R3_HOME, (n, 1))


def tcp():
    p, R = kin().forward(pl.kinematics.MANUTEC_R3_HOME)
    return p, R


def moving_run():
    """A 6-joint run that moves joint 0 by 0.3 rad in 1 s between rests (true = measured)."""
    t = np.arange(200) * 0.008
    q = home_cmds(200)
    q[:, 0] += 0.3 * np.clip(t - 0.3, 0.0, 1.0)
    return pl.Run(dt=0.008, command=q, measured=q, true=q)


def tracked():
    return pl.sim.LaserTracker(kin(), clock_offset=2.0).measure(moving_run())


def small_circle(**kwargs):
    x, y, z = tcp()[0]
    return pl.paths.circle(center=(x, y + 0.05, z), radius=0.05, speed=0.2, settle=0.0, **kwargs)


def rotations(n, edit=None):
    R = np.repeat(pl.paths.ORIENTATIONS["downside"][None], n, axis=0)
    if edit is not None:
        edit(R)
    return R


def with_nan(a, index):
    a = np.array(a, dtype=float)
    a[index] = np.nan
    return a


def excitation(n=400, seed=1):
    rng = np.random.default_rng(seed)
    return np.cumsum(rng.choice([-1e-3, 1e-3], size=(n, 2)), axis=0)


def contact():
    return pl.contact.ContourContact(pl.contact.Contour.irregular((0.8, 0.0, 0.8)))


class ShortRuns:
    """A robot adapter whose runs miss their last sample."""

    def __init__(self):
        self._plant = plant()
        self.n_joints, self.dt, self.limits, self.resolution = 2, 0.008, self._plant.limits, self._plant.resolution

    def execute(self, commands):
        run = self._plant.execute(commands)
        return pl.Run(dt=run.dt, command=np.asarray(run.command)[:-1], measured=np.asarray(run.measured)[:-1])


def _csv(path: Path, header, columns) -> None:
    rows = zip(*columns)
    path.write_text("\n".join([",".join(header), *(",".join(repr(float(v)) for v in row) for row in rows)]) + "\n")


def write_cli_files(folder: Path) -> None:
    """Small inputs of the verbs at the sim's 8 ms (some wrong on purpose), N rows each."""
    sim = '[robot]\nname = "r3"\njoints = 6\ndt = {}\n[connection]\nkind = "sim"\n'
    (folder / "robot.toml").write_text(sim.format(0.008))
    (folder / "fast.toml").write_text(sim.format(0.004))
    (folder / "bad.toml").write_text(sim.format(-1))
    (folder / "huge_dt.toml").write_text(sim.format(1e308))
    study = '[robot]\npayload = {}\n[[paths]]\nshape = "circle"\nsize = 0.1\nspeed = 0.2\n'
    (folder / "study.toml").write_text(study.format(15))
    (folder / "bad_study.toml").write_text(study.format("[5, -1]"))
    r3_limits = pl.sim.ManutecR3().limits
    rsi_limits = "".join(f"{key} = {getattr(r3_limits, key).tolist()}\n" for key in ("position_min", "position_max", "speed", "acceleration"))
    (folder / "huge_dt_rsi.toml").write_text(f'[robot]\nname = "kr"\njoints = 6\ndt = 1e308\nunits = "rad"\n[limits]\n{rsi_limits}[connection]\nkind = "rsi"\n')
    t = np.arange(N) * 0.008
    q = pl.kinematics.MANUTEC_R3_HOME + 0.02 * np.outer(1 - np.cos(2 * np.pi * np.arange(N) / (N - 1)), np.ones(6))  # rest to rest
    commands = ["time", *(f"command_{i}" for i in range(1, 7))]
    pl.io.write_commands(folder / "motion.csv", q, 0.008)
    pl.io.write_commands(folder / "motion_deg.csv", q, 0.008, degrees=True)
    pl.io.write_commands(folder / "motion_4ms.csv", q, 0.004)
    pl.io.write_commands(folder / "five.csv", q[:, :5], 0.008)
    jittery = t.copy()
    jittery[10] += 0.002  # a quarter period off the grid
    _csv(folder / "jitter.csv", commands, [jittery, *q.T])
    joints = ["time", *(f"q_{i}" for i in range(1, 7))]
    _csv(folder / "path.csv", joints, [t, *q.T])
    _csv(folder / "path_deg.csv", joints, [t, *np.degrees(q).T])
    _csv(folder / "nojoints.csv", ["time", "a_1", "a_2"], [t, q[:, 0], q[:, 1]])
    run = pl.Run(dt=0.008, command=q, measured=q)
    pl.io.write_log(folder / "log.csv", run)
    pl.io.write_log(folder / "log_deg.csv", run, degrees=True)
    pl.io.write_log(folder / "log_4ms.csv", pl.Run(dt=0.004, command=q, measured=q))
    _csv(folder / "log_jitter.csv", [*commands, *(f"measured_{i}" for i in range(1, 7))], [jittery, *q.T, *q.T])
    models = {"model.npz": 0.008, "model_4ms.npz": 0.004}
    for name, dt in models.items():
        pl.JointModels(dt=dt, command_dt=dt, n_t=(1,) * 6, g=([0.5, 0.5],) * 6, g0=np.zeros(6), noise_std=np.full(6, 1e-5)).save(folder / name)
    for name, dt in (("ff.npz", 0.008), ("ff_4ms.npz", 0.004)):
        pl.Feedforward.from_coefficients(np.tile([1.0, 0.0], (6, 1)), n_t=(1,) * 6, command_dt=dt).save(folder / name)
    bad_cell = (folder / "motion.csv").read_text().splitlines()
    bad_cell[5] = ",".join(cell if i != 3 else "x" for i, cell in enumerate(bad_cell[5].split(",")))
    (folder / "bad_cell.csv").write_text("\n".join(bad_cell) + "\n")
    (folder / "motion.txt").write_text((folder / "motion.csv").read_text())
    _csv(folder / "log_three.csv", [*commands[:4], *(f"measured_{i}" for i in range(1, 7))], [t, *q.T[:3], *q.T])  # 3 command, 6 measured columns
    pl.io.write_log(folder / "log_named.csv", run, columns={"command": "cmd_{}", "measured": "act_{}"})
    iteration = pl.learning.Iteration(0, True, 1.0, np.zeros(6), np.zeros(6), (), None, None)
    shifted = q + [0.0, 0.01, 0.0, 0.0, 0.0, 0.0]  # another path than path.csv: joint 2 moved
    other = pl.Run(dt=0.008, command=shifted, measured=shifted)
    pl.LearnResult(runs=(other,), history=(iteration,), best_iteration=0, stop_reason="done").save(folder / "learned_other.npz")
    (folder / "slow_rsi.toml").write_text(
        f'[robot]\nname = "kr"\njoints = 6\ndt = 0.004\nunits = "rad"\n[limits]\n{rsi_limits.replace("speed = [3.0,", "speed = [1e-06,")}[connection]\nkind = "rsi"\n'
    )
    (folder / "existing.csv").write_text("mine\n")
    (folder / "existing.npz").write_bytes(b"mine")
    (folder / "afile").write_text("a file, not a folder\n")
    (folder / "folder.csv").mkdir()
    (folder / "evaluated").mkdir()
    (folder / "evaluated" / "errors.json").write_text("{}\n")


@pytest.fixture(scope="module", autouse=True)
def cli_files(tmp_path_factory):
    folder = tmp_path_factory.mktemp("cli-inputs")
    write_cli_files(folder)
    SWEEP["folder"] = folder
    yield folder
    SWEEP.clear()


E = pl.ShapeError
NF = pl.NonFiniteError
PE = pl.PeriodError

CASES = [
    # ------------------------------------------------------------ JointLimits, Run, TimeSeries
    (
        "limits complex",
        lambda: call(pl.JointLimits, [-1 + 1j, -1.0], [1.0, 1.0], [1.0, 1.0], [1.0, 1.0]),
        E,
        "position_min: expected a vector of real numbers, got complex",
    ),
    ("limits strings", lambda: call(pl.JointLimits, [-1.0, -1.0], [1.0, 1.0], ["1", "1"], [1.0, 1.0]), E, "speed: expected a vector of real numbers"),
    ("limits sizes", lambda: call(pl.JointLimits, [-1.0, -1.0], [1.0, 1.0, 1.0], [1.0, 1.0], [1.0, 1.0]), E, "position_max: expected 2 values, got 3"),
    (
        "limits order",
        lambda: call(pl.JointLimits, [-1.0, 1.0], [1.0, 1.0], [1.0, 1.0], [1.0, 1.0]),
        ValueError,
        "position_max: joint 1 has position_max 1.0 <= position_min 1.0",
    ),
    ("limits nan", lambda: call(pl.JointLimits, [-1.0, -1.0], [1.0, 1.0], [1.0, 1.0], [1.0, np.nan]), NF, "acceleration: joint 1 is nan"),
    ("limits negative speed", lambda: call(pl.JointLimits, [-1.0, -1.0], [1.0, 1.0], [1.0, -1.0], [1.0, 1.0]), ValueError, "speed: expected positive limits"),
    ("check complex", lambda: call(limits2().check, q2() + 0.05j, 0.008), E, "commands: expected an array .* of real numbers, got complex numbers"),
    ("check bool", lambda: call(limits2().check, np.zeros((N, 2), dtype=bool), 0.008), E, "commands: .* got booleans"),
    ("check object", lambda: call(limits2().check, np.array([[0.0, None]] * 4, dtype=object), 0.008), E, "commands: .* got Python objects"),
    ("check strings", lambda: call(limits2().check, [["0.1", "0.2"]] * 4, 0.008), E, "commands: .* of real numbers"),
    ("check dt string", lambda: call(limits2().check, q2(), "0.008"), ValueError, "dt: expected a real number, got '0.008'"),
    ("check dt negative", lambda: call(limits2().check, q2(), -0.008), ValueError, "dt: expected a finite number > 0"),
    ("check period", lambda: call(limits2().check, q2(dt=0.016), 0.008), PE, "commands: sampled every 0.016 s, but dt is 0.008 s"),
    ("check nan", lambda: call(limits2().check, with_nan(q2(), (7, 1)), 0.008), NF, "commands: sample 7, joint 1 is nan"),
    (
        "check position",
        lambda: call(limits2().check, q2() + [0.0, 1.0], 0.008),
        pl.LimitError,
        "commands: sample 0, joint 1 is 1.1 rad, above position_max 1 rad",
    ),
    ("run dt string", lambda: call(pl.Run, dt="0.008", command=q2(), measured=q2()), ValueError, "dt: expected a real number, got '0.008'"),
    ("run dt bool", lambda: call(pl.Run, dt=True, command=q2(), measured=q2()), ValueError, "dt: expected a real number, got True"),
    ("run shapes", lambda: call(pl.Run, dt=0.008, command=q2(), measured=q2(N - 1)), E, r"measured: expected shape \(40, 2\) like command, got \(39, 2\)"),
    ("run nan", lambda: call(pl.Run, dt=0.008, command=with_nan(q2(), (3, 0)), measured=q2()), NF, "command: sample 3, joint 0 is nan"),
    ("run period", lambda: call(pl.Run, dt=0.008, command=q2(), measured=q2(dt=0.004)), PE, "measured: sampled every 0.004 s, but the run's dt is 0.008 s"),
    ("run wrench", lambda: call(pl.Run, dt=0.008, command=q2(), measured=q2(), wrench=np.zeros((N, 3))), E, r"wrench: expected shape \(40, 6\)"),
    ("series dt", lambda: call(pl.TimeSeries, np.zeros((3, 2)), 0.0), ValueError, "dt: expected a finite number > 0, got 0.0"),
    ("series mix", lambda: call(np.add, q2(dt=0.008), q2(dt=0.004)), PE, "numpy.add: combines series sampled every 0.004 s and every 0.008 s"),
    # ------------------------------------------------------------ robots
    ("r3 payload", lambda: call(pl.sim.ManutecR3, payload=-1.0), ValueError, "payload_mass: expected a finite number >= 0"),
    ("r3 seed string", lambda: call(pl.sim.ManutecR3, seed="abc"), ValueError, "seed: expected .*'abc'"),
    ("r3 seed negative", lambda: call(pl.sim.ManutecR3, seed=-1), ValueError, "seed: expected .*-1"),
    ("r3 seed float", lambda: call(pl.sim.ManutecR3, seed=1.5), ValueError, "seed: expected .*1.5"),
    ("r3 parameters", lambda: call(pl.sim.ManutecR3, parameters="fast"), TypeError, "parameters: expected a ManutecR3Parameters, got str"),
    ("r3 tool", lambda: call(pl.sim.ManutecR3, tool_offset=[0.0, 0.1]), E, "tool_offset: expected 3 values, got 2"),
    ("r3 contact", lambda: call(pl.sim.ManutecR3, contact="wall"), TypeError, "contact: expected a pathlearn.contact.ContourContact, got str"),
    ("r3 kp", lambda: call(pl.sim.ManutecR3, kp=[1.0, 2.0]), E, r"kp: expected shape \(6,\), got \(2,\)"),
    ("execute complex", lambda: call(r3().execute, home_cmds() + 0.05j), E, "commands: .* got complex numbers"),
    ("execute strings", lambda: call(r3().execute, home_cmds().astype(str)), E, "commands: .* got strings"),
    ("execute bool", lambda: call(r3().execute, np.ones((N, 6), dtype=bool)), E, "commands: .* got booleans"),
    ("execute 1-D", lambda: call(r3().execute, home_cmds()[0]), E, r"commands: expected a 2-D array of shape \(n_samples, 6\)"),
    ("execute joints", lambda: call(r3().execute, home_cmds()[:, :5]), E, r"commands: expected 6 joints \(columns\), got shape \(40, 5\)"),
    ("execute nan", lambda: call(r3().execute, with_nan(home_cmds(), (3, 2))), NF, "commands: sample 3, joint 2 is nan"),
    ("execute period", lambda: call(r3().execute, pl.TimeSeries(home_cmds(), 0.004)), PE, "commands: sampled every 0.004 s, but robot.dt is 0.008 s"),
    (
        "execute jump",
        lambda: call(r3().execute, home_cmds() + np.r_[np.zeros(20), np.full(20, 0.1)][:, None]),
        pl.LimitError,
        "commands: the speed from sample 19 to 20 on joint 0",
    ),
    ("plant coefficients", lambda: call(pl.sim.LinearPlant, "taps"), E, r"b\[0\]: expected a vector of real numbers, got str"),
    ("plant seed", lambda: call(plant, seed="abc"), ValueError, "seed: expected .*'abc'"),
    ("plant dt", lambda: call(plant, dt=0.0), ValueError, "dt: expected a finite number > 0"),
    ("plant unstable", lambda: call(pl.sim.LinearPlant, [[1.0]], [[1.0, -1.5]]), ValueError, r"a\[0\]: joint 0 is not asymptotically stable"),
    ("plant execute period", lambda: call(plant().execute, q2(dt=0.004)), PE, "commands: sampled every 0.004 s, but robot.dt is 0.008 s"),
    ("tracker kinematics", lambda: call(pl.sim.LaserTracker, "r3"), TypeError, "kinematics: expected a pathlearn.kinematics.Kinematics"),
    ("tracker rate", lambda: call(pl.sim.LaserTracker, kin(), rate=-1.0), ValueError, "rate: expected a finite number > 0, got -1.0"),
    ("tracker dropout", lambda: call(pl.sim.LaserTracker, kin(), dropout=1.5), ValueError, r"dropout: expected a fraction of lost samples in \[0, 1\)"),
    ("tracker station", lambda: call(pl.sim.LaserTracker, kin(), station=[1.0, np.nan, 0.0]), NF, "station: coordinate 1 is nan"),
    (
        "tracker real run",
        lambda: call(pl.sim.LaserTracker(kin()).measure, pl.Run(dt=0.008, command=home_cmds(), measured=home_cmds())),
        ValueError,
        "run.true: is None",
    ),
    (
        "align measurement",
        lambda: call(pl.sensing.align, home_cmds(), moving_run(), kin()),
        TypeError,
        "measurement: expected a pathlearn.TcpMeasurement, got ndarray",
    ),
    ("align window", lambda: call(pl.sensing.align, tracked(), moving_run(), kin(), window=0.0), ValueError, "window: expected a finite number > 0, got 0.0"),
    (
        "align drift",
        lambda: call(pl.sensing.align, tracked(), moving_run(), kin(), drift="fast"),
        ValueError,
        r"drift: expected a real number \(clock rate minus 1\), got 'fast'",
    ),
    (
        "align offset",
        lambda: call(pl.sensing.align, tracked(), moving_run(), kin(), offset=40.0),
        ValueError,
        "measurement: does not overlap the run with the offset given",
    ),
    # ------------------------------------------------------------ paths and kinematics
    (
        "path zero rotations",
        lambda: call(pl.paths.Path, dt=0.008, position=np.zeros((5, 3)), rotation=np.zeros((5, 3, 3))),
        ValueError,
        r"rotation: sample 0: expected a rotation matrix \(orthonormal to 1e-06, det \+1\), got max \|R\^T R - I\| = 1",
    ),
    (
        "path scaled rotation",
        lambda: call(pl.paths.Path, dt=0.008, position=np.zeros((5, 3)), rotation=rotations(5, lambda R: R.__setitem__(3, 1.01 * R[3]))),
        ValueError,
        r"rotation: sample 3: expected a rotation matrix .* = 0.0201",
    ),
    (
        "path reflection",
        lambda: call(pl.paths.Path, dt=0.008, position=np.zeros((5, 3)), rotation=-np.eye(3)),
        ValueError,
        r"rotation: expected a rotation matrix .*det R = -1 \(a reflection\)",
    ),
    (
        "path nan position",
        lambda: call(pl.paths.Path, dt=0.008, position=with_nan(np.zeros((5, 3)), (2, 1)), rotation=np.eye(3)),
        NF,
        "position: sample 2, coordinate 1 is nan",
    ),
    (
        "path dt string",
        lambda: call(pl.paths.Path, dt="0.008", position=np.zeros((5, 3)), rotation=np.eye(3)),
        ValueError,
        "dt: expected a real number, got '0.008'",
    ),
    (
        "sampled nan rotation",
        lambda: call(pl.paths.sampled, np.zeros((8, 3)), dt=0.008, orientation=rotations(8, lambda R: R.__setitem__((5, 0, 0), np.nan))),
        NF,
        r"orientation: sample 5: element \[0, 0\] is nan",
    ),
    ("sampled columns", lambda: call(pl.paths.sampled, np.zeros((8, 2)), dt=0.008), E, "positions: expected 3 coordinates"),
    ("circle speed string", lambda: call(pl.paths.circle, (1.0, 0.0, 1.0), 0.1, "fast"), ValueError, "speed: expected a real number, got 'fast'"),
    ("circle speed none", lambda: call(pl.paths.circle, (1.0, 0.0, 1.0), 0.1, None), ValueError, "speed: expected a number, got None"),
    ("circle radius", lambda: call(pl.paths.circle, (1.0, 0.0, 1.0), -0.1, 0.2), ValueError, "radius: expected a finite number > 0"),
    ("circle plane", lambda: call(pl.paths.circle, (1.0, 0.0, 1.0), 0.1, 0.2, plane="diagonal"), ValueError, "plane: expected one of"),
    (
        "circle tiny dt",
        lambda: call(pl.paths.circle, (1.0, 0.0, 1.0), 0.1, 0.2, dt=1e-8),
        ValueError,
        "dt: would need 3.34e\\+08 samples .* more than the maximum 1e\\+07",
    ),
    ("circle centre", lambda: call(pl.paths.circle, (1.0, 0.0), 0.1, 0.2), E, "center: expected 3 values, got 2"),
    ("circle orientation", lambda: call(pl.paths.circle, (1.0, 0.0, 1.0), 0.1, 0.2, orientation="sideways"), ValueError, "orientation: expected one of"),
    ("line same point", lambda: call(pl.paths.line, (1.0, 0.0, 1.0), (1.0, 0.0, 1.0), 0.2), ValueError, "end: expected a point different from start"),
    ("rectangle corners", lambda: call(pl.paths.rectangle, (1.0, 0.0, 1.0), 0.1, 0.1, 0.2, corner_radius=0.05), ValueError, "corner_radius: expected at most"),
    ("concatenate none", lambda: call(pl.paths.concatenate), ValueError, "paths: expected at least one Path, got none"),
    ("concatenate gap", lambda: call(pl.paths.concatenate, small_circle(), small_circle(plane="vertical")), ValueError, r"paths\[1\]: starts .* mm away"),
    ("concatenate periods", lambda: call(pl.paths.concatenate, small_circle(), small_circle(dt=0.004)), ValueError, r"paths\[1\]: dt 0.004 s differs"),
    ("resample bare", lambda: call(pl.paths.resample, np.zeros((5, 2)), 0.004), ValueError, "source_dt: expected the period"),
    ("resample dt", lambda: call(pl.paths.resample, small_circle(), 0.0), ValueError, "dt: expected a finite number > 0"),
    ("resample carried", lambda: call(pl.paths.resample, q2(dt=0.004), 0.008, source_dt=0.008), PE, "source_dt: 0.008 s, but x carries the period 0.004 s"),
    ("resample tiny", lambda: call(pl.paths.resample, small_circle(), 1e-9), ValueError, "dt: would need"),
    (
        "to_joints robot",
        lambda: call(pl.paths.to_joints, small_circle(), r3()),
        TypeError,
        r"kinematics: expected a pathlearn.kinematics.Kinematics \(a robot\? pass robot.kinematics\), got ManutecR3",
    ),
    ("to_joints path", lambda: call(pl.paths.to_joints, "circle", kin()), TypeError, "path: expected a pathlearn.paths.Path, got str"),
    ("to_joints q0", lambda: call(pl.paths.to_joints, small_circle(), kin(), q0=[0.0] * 5), E, "q0: expected 6 values, got 5"),
    (
        "to_joints reach",
        lambda: call(pl.paths.to_joints, pl.paths.circle((3.0, 0.0, 1.0), 0.1, 0.2), kin()),
        pl.LimitError,
        "path: sample 0 at .* m is out of the arm's reach",
    ),
    (
        "to_joints limits",
        lambda: call(pl.paths.to_joints, small_circle(), kin(), limits="tight"),
        TypeError,
        "limits: expected a pathlearn.JointLimits, got str",
    ),
    ("inverse zero rotation", lambda: call(kin().inverse, tcp()[0][None], np.zeros((3, 3))), ValueError, r"rotation: expected a rotation matrix .*= 1:"),
    ("inverse doubled rotation", lambda: call(kin().inverse, tcp()[0][None], 2 * tcp()[1]), ValueError, r"rotation: expected a rotation matrix .*= 3:"),
    (
        "inverse nan rotation",
        lambda: call(kin().inverse, np.tile(tcp()[0], (3, 1)), np.stack([tcp()[1]] * 2 + [with_nan(tcp()[1], (1, 2))])),
        NF,
        r"rotation: sample 2: element \[1, 2\] is nan",
    ),
    ("inverse position shape", lambda: call(kin().inverse, np.zeros((4, 2)), np.eye(3)), E, r"position: expected shape \(n_samples, 3\)"),
    ("inverse nan", lambda: call(kin().inverse, with_nan(np.tile(tcp()[0], (3, 1)), (2, 0)), tcp()[1]), ValueError, "position: sample 2"),
    ("forward joints", lambda: call(kin().forward, np.zeros(5)), E, "q: expected 6 joints"),
    ("jacobian nan", lambda: call(kin().jacobian, with_nan(np.zeros((3, 6)), (1, 4))), NF, "q: sample 1, joint 4 is nan"),
    # ------------------------------------------------------------ identification
    ("motion none", lambda: call(pl.training_motion, None), TypeError, "robot: expected a PositionControlledRobot"),
    ("motion seed string", lambda: call(pl.training_motion, plant(), seed="abc"), ValueError, "seed: expected a seed, an integer >= 0, got 'abc'"),
    ("motion seed negative", lambda: call(pl.training_motion, plant(), seed=-1), ValueError, "seed: expected a seed, an integer >= 0, got -1"),
    ("motion seed float", lambda: call(pl.training_motion, plant(), seed=1.5), ValueError, "seed: expected a seed, an integer >= 0, got 1.5"),
    ("motion samples", lambda: call(pl.training_motion, plant(), n_samples=3), ValueError, "n_samples: expected an integer >= 8"),
    ("motion period", lambda: call(pl.training_motion, plant(), period=0.005), ValueError, "period: expected a positive integer multiple of dt = 0.008 s"),
    (
        "motion amplitude",
        lambda: call(pl.training_motion, plant(), amplitude=1.0),
        pl.LimitError,
        "amplitude: joint 1: an excitation of 1 rad leaves the robot's limits; at most about 0.0144 rad fits",
    ),
    ("motion huge", lambda: call(pl.training_motion, plant(), n_samples=10**9), ValueError, "n_samples: would need"),
    ("motion period huge", lambda: call(pl.training_motion, plant(), period=1e308), ValueError, "period: expected .* at most 1e\\+07 times it, got 1e\\+308 s"),
    (
        "identify period huge",
        lambda: call(pl.identify, excitation(), excitation(), dt=0.008, period=1e308),
        ValueError,
        "period: expected .* at most 1e\\+07 times it",
    ),
    (
        "r3 dt huge",
        lambda: call(pl.sim.ManutecR3Parameters, dt=1e308),
        ValueError,
        "dt: expected a positive whole multiple of the servo period 0.001 s, at most",
    ),
    (
        "rsi limits below the wire",
        lambda: call(
            pl.robots.KukaRsi, dt=0.004, limits=pl.JointLimits(r3().limits.position_min, r3().limits.position_max, [1e-6] * 6, r3().limits.acceleration)
        ),
        ValueError,
        r"limits: expected speed limits above 8.72665e-06 rad/s, what the wire's rounding .* got \[1e-06, ",
    ),
    ("egm dt huge", lambda: call(pl.robots.AbbEgm, dt=1e308, limits=r3().limits), ValueError, "dt: expected a controller cycle of at most 1 s, got 1e\\+308 s"),
    ("identify dt string", lambda: call(pl.identify, excitation(), excitation(), dt="0.008"), ValueError, "dt: expected a real number, got '0.008'"),
    ("identify no dt", lambda: call(pl.identify, excitation(), excitation()), ValueError, "dt: expected the sample period"),
    ("identify lengths", lambda: call(pl.identify, excitation(), excitation()[:-1], dt=0.008), E, "y: expected 400 samples like u, got 399"),
    ("identify constant", lambda: call(pl.identify, np.ones((400, 2)), excitation(), dt=0.008), pl.ExcitationError, "u: joint 0 is commanded a constant"),
    (
        "identify unrelated",
        lambda: call(pl.identify, excitation(seed=1), excitation(seed=2), dt=0.008),
        pl.ExcitationError,
        "y: joint 0: the commands explain only",
    ),
    (
        "identify period",
        lambda: call(pl.identify, pl.TimeSeries(excitation(), 0.004), excitation(), dt=0.008),
        PE,
        "u: sampled every 0.004 s, but dt is 0.008 s",
    ),
    (
        "identify two periods",
        lambda: call(pl.identify, pl.TimeSeries(excitation(), 0.004), pl.TimeSeries(excitation(), 0.008)),
        PE,
        "y: sampled every 0.008 s, but the period of u is 0.004 s",
    ),
    ("identify n_g", lambda: call(pl.identify, excitation(), excitation(), dt=0.008, n_g=0), ValueError, "n_g: expected an integer >= 1, got 0"),
    ("identify complex", lambda: call(pl.identify, excitation() * 1j, excitation(), dt=0.008), E, "u: .* got complex numbers"),
    ("identify short", lambda: call(pl.identify, excitation(20), excitation(20), dt=0.008), E, "u: too few samples for the model order"),
    (
        "model nan tap",
        lambda: call(pl.JointModels, dt=0.008, command_dt=0.008, n_t=(1,), g=([0.5, np.nan],), g0=[0.0], noise_std=[0.0]),
        NF,
        r"g\[0\]: tap 1 is nan",
    ),
    (
        "model periods",
        lambda: call(pl.JointModels, dt=0.012, command_dt=0.008, n_t=(1,), g=([1.0],), g0=[0.0], noise_std=[0.0]),
        ValueError,
        "dt: expected a positive integer multiple of dt = 0.008 s, got 0.012 s",
    ),
    (
        "model taps",
        lambda: call(pl.JointModels, dt=0.008, command_dt=0.008, n_t=(1, 1), g=([1.0],), g0=[0.0, 0.0], noise_std=[0.0, 0.0]),
        E,
        "g: expected 2 impulse responses",
    ),
    ("model predict", lambda: call(model2().predict, np.zeros((5, 3))), E, "u: expected 2 joints"),
    # ------------------------------------------------------------ learning
    ("learn model", lambda: call(pl.learn_path, plant(), q2(), "model", progress=False), TypeError, "model: expected JointModels"),
    ("learn robot", lambda: call(pl.learn_path, None, q2(), model2(), progress=False), TypeError, "robot: expected a PositionControlledRobot"),
    (
        "learn kinematics",
        lambda: call(pl.learn_path, plant(), q2(), model2(), kinematics="wrong", progress=False),
        TypeError,
        "kinematics: expected a pathlearn.kinematics.Kinematics .*got str",
    ),
    ("learn period", lambda: call(pl.learn_path, plant(), q2(dt=0.004), model2(), progress=False), PE, "q_des: sampled every 0.004 s, but robot.dt is 0.008 s"),
    (
        "learn iterations",
        lambda: call(pl.learn_path, plant(), q2(), model2(), iterations=1.5, progress=False),
        ValueError,
        "iterations: expected an integer >= 0, got 1.5",
    ),
    (
        "learn short runs",
        lambda: call(pl.learn_path, ShortRuns(), q2(), model2(), progress=False),
        E,
        r"robot ShortRuns: execute\(\) returned measured of shape \(39, 2\)",
    ),
    ("learn nan", lambda: call(pl.learn_path, plant(), with_nan(q2(), (5, 1)), model2(), progress=False), NF, "q_des: sample 5, joint 1 is nan"),
    ("within limits type", lambda: call(pl.learning.within_limits, q2(), q2(), "limits", 0.008), TypeError, "limits: expected JointLimits, got str"),
    (
        "within limits period",
        lambda: call(pl.learning.within_limits, q2(), q2(dt=0.008), limits2(), 0.016),
        PE,
        "commands: sampled every 0.008 s, but dt is 0.016 s",
    ),
    ("within limits shapes", lambda: call(pl.learning.within_limits, q2(), q2(N - 1), limits2(), 0.008), E, r"commands: expected shape \(40, 2\) like nominal"),
    ("inverse kalman taps", lambda: call(pl.learning.inverse_kalman, np.zeros(20), [], 1, noise_std=1.0, prior_std=1.0), E, "g: expected at least one tap"),
    (
        "inverse kalman noise",
        lambda: call(pl.learning.inverse_kalman, np.zeros(20), [1.0], 1, noise_std=0.0, prior_std=1.0),
        ValueError,
        "noise_std: expected positive values",
    ),
    # ------------------------------------------------------------ feedforward
    ("ff n_w", lambda: call(pl.Feedforward(n_w=0).fit, q2(), q2(), model=model2()), ValueError, "n_w: expected an integer >= 1, got 0"),
    ("ff model", lambda: call(pl.Feedforward().fit, q2(), q2(), model=None), TypeError, "model: expected JointModels"),
    ("ff fit period", lambda: call(pl.Feedforward().fit, q2(dt=0.004), q2(), model=model2()), PE, "w: sampled every 0.004 s, but model.command_dt is 0.008 s"),
    ("ff fit shapes", lambda: call(pl.Feedforward().fit, q2(), q2(N - 1), model=model2()), E, r"u_new\[0\]: expected shape \(40, 2\) like w\[0\]"),
    ("ff unfitted", lambda: call(pl.Feedforward().apply, q2()), pl.NotFittedError, "not fitted yet"),
    ("ff apply period", lambda: call(ff2().apply, q2(dt=0.016)), PE, "w: sampled every 0.016 s, but the filter's command_dt_ is 0.008 s"),
    (
        "ff coefficients nan",
        lambda: call(pl.Feedforward.from_coefficients, np.where(np.arange(18).reshape(3, 6) == 16, np.nan, 0.1), n_t=(1, 1, 1), command_dt=0.008),
        NF,
        "r: joint 2, tap 4 is nan",
    ),
    ("ff step nan", lambda: call(ff2().stream().step, [0.0, np.nan]), NF, "w_k: joint 1 is nan"),
    ("ff process joints", lambda: call(ff2().stream().process, np.zeros((5, 3))), E, "chunk: expected 2 joints"),
    ("ff process period", lambda: call(ff2().stream().process, q2(dt=0.004)), PE, "chunk: sampled every 0.004 s, but the filter's command_dt is 0.008 s"),
    ("ff forces refused", lambda: call(ff2().apply, q2(), forces=q2()), ValueError, "forces: this Feedforward has no force taps"),
    # ------------------------------------------------------------ metrics
    ("errors robot", lambda: call(pl.metrics.path_errors, r3(), home_cmds(), home_cmds()), TypeError, "kinematics: expected .*got ManutecR3"),
    ("errors none", lambda: call(pl.metrics.path_errors, None, home_cmds(), home_cmds()), TypeError, "kinematics: expected .*got NoneType"),
    ("errors shapes", lambda: call(pl.metrics.path_errors, kin(), home_cmds(), home_cmds(N - 1)), E, r"q_actual: expected shape \(40, 6\) like q_des"),
    ("errors window", lambda: call(pl.metrics.path_errors, kin(), home_cmds(), home_cmds(), window=0), ValueError, "window: expected an integer >= 1"),
    (
        "errors periods",
        lambda: call(pl.metrics.path_errors, kin(), pl.TimeSeries(home_cmds(), 0.004), pl.TimeSeries(home_cmds(), 0.008)),
        PE,
        "q_actual: sampled every 0.008 s, but q_des.dt is 0.004 s",
    ),
    # ------------------------------------------------------------ contact
    (
        "forces swapped",
        lambda: call(pl.contact.predicted_joint_forces, home_cmds(), contact(), kin(), dt=0.008),
        TypeError,
        "kinematics: expected a pathlearn.kinematics.Kinematics, got ContourContact",
    ),
    ("forces no dt", lambda: call(pl.contact.predicted_joint_forces, home_cmds(), kin(), contact()), ValueError, r"dt: expected the period \(s\) of q_des"),
    (
        "acceleration period",
        lambda: call(pl.contact.gripper_acceleration, kin(), contact(), pl.TimeSeries(home_cmds(), 0.004), 0.008),
        PE,
        "q: sampled every 0.004 s, but dt is 0.008 s",
    ),
    (
        "acceleration swapped",
        lambda: call(pl.contact.gripper_acceleration, contact(), kin(), home_cmds(), 0.008),
        TypeError,
        "kinematics: expected a pathlearn.kinematics.Kinematics, got ContourContact",
    ),
    (
        "tracking contour",
        lambda: call(pl.contact.tracking_path, contact().contour, 0.1),
        TypeError,
        "contact: expected a pathlearn.contact.ContourContact, got Contour",
    ),
    ("contour radius", lambda: call(pl.contact.Contour, (0.8, 0.0, 0.8), -0.1), ValueError, "radius: expected a finite number > 0"),
    (
        "sensor stiffness",
        lambda: call(pl.contact.CompliantSensor, translational_stiffness=-1.0),
        ValueError,
        "translational_stiffness: expected a finite number > 0",
    ),
    ("evaluate none", lambda: call(pl.contact.evaluate_tracking, [], kin(), contact()), ValueError, "runs: expected at least one Run, got none"),
    # ------------------------------------------------------------ studies
    (
        "study spec payload",
        lambda: call(pl.study.read_spec, {"robot": {"payload": -1}, "paths": [{"shape": "circle", "size": 0.1, "speed": 0.2}]}),
        pl.FormatError,
        r"spec: \[robot\]\.payload: expected a number >= 0 kg, got -1",
    ),
    ("study spec no paths", lambda: call(pl.study.read_spec, {"robot": {"payload": 5}}), pl.FormatError, r"spec: \[\[paths\]\]: missing"),
    ("study run spec type", lambda: call(pl.study.run, 3), TypeError, "spec: expected a study file"),
    ("study run spec file", lambda: call(pl.study.run, f("bad_study.toml")), pl.FormatError, r"bad_study\.toml: \[robot\]\.payload: .* got -1 \(item 2\)"),
    # ------------------------------------------------------------ command line
    ("cli circle speed", lambda: cli("circle", "--speed", "-1"), CliError, "speed: expected a finite number > 0"),
    ("cli circle speed text", lambda: cli("circle", "--speed", "fast"), CliError, "--speed: invalid float value: 'fast'"),
    ("cli circle seed", lambda: cli("circle", "--seed", "-1"), CliError, "seed"),
    ("cli demo out under a file", lambda: cli("demo", "--out", "/etc/hostname/report"), CliError, "--out"),
    ("cli demo out unwritable", lambda: cli("demo", "--out", "/proc/pathlearn"), CliError, "--out"),
    ("cli demo json under a file", lambda: cli("demo", "--json", f("afile/r.json")), CliError, "--json: .*afile is a file, not a folder"),
    ("cli unknown verb", lambda: cli("dance"), CliError, "invalid choice: 'dance'"),
    # ------------------------------------------------------------ command line: the verbs that read files
    ("cli study missing", lambda: cli("study", f("none.toml"), "--out", f("st")), CliError, "none.toml: no such file"),
    (
        "cli study bad",
        lambda: cli("study", f("bad_study.toml"), "--out", f("st")),
        CliError,
        named("bad_study.toml") + r"\[robot\]\.payload: expected a number >= 0 kg",
    ),
    (
        "cli study out not a study's",
        lambda: cli("study", f("study.toml"), "--out", f("")),
        CliError,
        "--out: .* holds .*, not written by pathlearn study; use --force",
    ),
    ("cli study workers", lambda: cli("study", f("study.toml"), "--workers", "0"), CliError, "--workers: expected a number of worker processes >= 1, got '0'"),
    ("cli excitation robot missing", lambda: cli("excitation", "--robot", f("none.toml"), "-o", f("m.csv")), CliError, "--robot: no such file: .*none.toml"),
    (
        "cli excitation robot bad",
        lambda: cli("excitation", "--robot", f("bad.toml"), "-o", f("m.csv")),
        CliError,
        named("bad.toml") + r"\[robot\]\.dt: expected a positive",
    ),
    (
        "cli excitation out folder missing",
        lambda: cli("excitation", "--robot", f("robot.toml"), "-o", f("no/m.csv")),
        CliError,
        "-o: the folder .*no' of .*m.csv' does not exist",
    ),
    (
        "cli excitation out under a file",
        lambda: cli("excitation", "--robot", f("robot.toml"), "-o", f("afile/m.csv")),
        CliError,
        "-o: .*afile' is a file, not a folder",
    ),
    (
        "cli excitation out is a folder",
        lambda: cli("excitation", "--robot", f("robot.toml"), "-o", f("folder.csv")),
        CliError,
        "-o: .*folder.csv' is a folder, expected a file name",
    ),
    ("cli excitation out suffix", lambda: cli("excitation", "--robot", f("robot.toml"), "-o", f("m.txt")), CliError, "-o: expected a file ending in .csv"),
    (
        "cli excitation out exists",
        lambda: cli("excitation", "--robot", f("robot.toml"), "-o", f("existing.csv")),
        CliError,
        "-o: .*existing.csv exists; use --force",
    ),
    (
        "cli excitation period",
        lambda: cli("excitation", "--robot", f("robot.toml"), "-o", f("m.csv"), "--period", "0.012"),
        CliError,
        "--period: expected a positive integer multiple of the robot period 0.008 s",
    ),
    (
        "cli excitation samples",
        lambda: cli("excitation", "--robot", f("robot.toml"), "-o", f("m.csv"), "--samples", "3"),
        CliError,
        "--samples: expected an integer >= 8, got 3",
    ),
    (
        "cli excitation period huge",
        lambda: cli("excitation", "--robot", f("robot.toml"), "-o", f("m.csv"), "--period", "1e308"),
        CliError,
        "--period: expected a positive integer multiple of the robot period 0.008 s, at most",
    ),
    (
        "cli excitation robot dt huge",
        lambda: cli("excitation", "--robot", f("huge_dt.toml"), "-o", f("m.csv")),
        CliError,
        named("huge_dt.toml") + r"\[robot\]\.dt: kind = 'sim': expected a positive whole multiple of the servo period",
    ),
    (
        "cli execute rsi dt huge",
        lambda: cli("execute", f("motion.csv"), "--robot", f("huge_dt_rsi.toml"), "-o", f("log_out.csv")),
        CliError,
        named("huge_dt_rsi.toml") + r"\[robot\]\.dt: expected a controller cycle of at most 1 s",
    ),
    (
        "cli excitation out unwritable",
        lambda: cli("excitation", "--robot", f("robot.toml"), "-o", "/proc/motion.csv"),
        CliError,
        "-o: cannot write into /proc",
    ),
    (
        "cli excitation robot limits below the wire",
        lambda: cli("excitation", "--robot", f("slow_rsi.toml"), "-o", f("m.csv")),
        CliError,
        named("slow_rsi.toml") + r"\[limits\]: expected speed limits above",
    ),
    (
        "cli execute out unwritable",
        lambda: cli("execute", f("motion.csv"), "--robot", f("robot.toml"), "-o", "/proc/log.csv"),
        CliError,
        "-o: cannot write into /proc",
    ),
    (
        "cli execute commands suffix",
        lambda: cli("execute", f("motion.txt"), "--robot", f("robot.toml"), "-o", f("log_out.csv")),
        CliError,
        "^pathlearn: error: commands: expected a file ending in .csv, .parquet, .pq",
    ),
    (
        "cli execute bad cell",
        lambda: cli("execute", f("bad_cell.csv"), "--robot", f("robot.toml"), "-o", f("log_out.csv")),
        CliError,
        named("bad_cell.csv") + r"line 6, column 'command_3': 'x' is not a number, expected an angle \(rad\)$",
    ),
    (
        "cli execute missing",
        lambda: cli("execute", f("none.csv"), "--robot", f("robot.toml"), "-o", f("log_out.csv")),
        CliError,
        "commands: no such file: .*none.csv",
    ),
    (
        "cli execute robot missing",
        lambda: cli("execute", f("motion.csv"), "--robot", f("none.toml"), "-o", f("log_out.csv")),
        CliError,
        "--robot: no such file: .*none.toml",
    ),
    (
        "cli execute path not commands",
        lambda: cli("execute", f("path.csv"), "--robot", f("robot.toml"), "-o", f("log_out.csv")),
        CliError,
        named("path.csv") + "no column 'command_1'; the file's columns are .*; a command file has time, command_1 .. command_n",
    ),
    (
        "cli execute joints",
        lambda: cli("execute", f("five.csv"), "--robot", f("robot.toml"), "-o", f("log_out.csv")),
        CliError,
        named("five.csv") + r"5 command columns \(command_1 ..\), the robot of .*robot.toml has 6 joints",
    ),
    (
        "cli execute degrees as radians",
        lambda: cli("execute", f("motion_deg.csv"), "--robot", f("robot.toml"), "-o", f("log_out.csv")),
        CliError,
        named("motion_deg.csv")
        + r"commands: joint 2 \(column command_2\) at time 0 s is 20 rad, above position_max .*; in degrees .* use --degrees; nothing was sent",
    ),
    (
        "cli execute period",
        lambda: cli("execute", f("motion_4ms.csv"), "--robot", f("robot.toml"), "-o", f("log_out.csv")),
        CliError,
        named("motion_4ms.csv") + "commands every 4 ms, the robot's period is 8 ms",
    ),
    (
        "cli execute jitter",
        lambda: cli("execute", f("jitter.csv"), "--robot", f("robot.toml"), "-o", f("log_out.csv")),
        CliError,
        named("jitter.csv") + "line 12, column 'time': .* off the uniform grid",
    ),
    (
        "cli execute out folder missing",
        lambda: cli("execute", f("motion.csv"), "--robot", f("robot.toml"), "-o", f("no/log.csv")),
        CliError,
        "-o: the folder .*no' of .*log.csv' does not exist",
    ),
    (
        "cli execute out under a file",
        lambda: cli("execute", f("motion.csv"), "--robot", f("robot.toml"), "-o", f("afile/log.csv")),
        CliError,
        "-o: .*afile' is a file, not a folder",
    ),
    (
        "cli execute out exists",
        lambda: cli("execute", f("motion.csv"), "--robot", f("robot.toml"), "-o", f("existing.csv")),
        CliError,
        "-o: .*existing.csv exists; use --force",
    ),
    ("cli identify missing", lambda: cli("identify", f("none.csv"), "-o", f("m.npz")), CliError, "log: no such file: .*none.csv"),
    (
        "cli identify columns",
        lambda: cli("identify", f("motion.csv"), "-o", f("m.npz")),
        CliError,
        named("motion.csv") + r"no column 'measured_1'.*; name the file's columns with --columns, e.g. --columns 'time=t,command=cmd_\{\},measured=act_\{\}'$",
    ),
    (
        "cli identify more measured than commands",
        lambda: cli("identify", f("log_three.csv"), "-o", f("m.npz")),
        CliError,
        named("log_three.csv") + r"6 measured columns .* but 3 command columns .*; list the columns to read with --columns, e.g. --columns 'measured=",
    ),
    (
        "cli identify columns unknown key",
        lambda: cli("identify", f("log_named.csv"), "-o", f("m.npz"), "--columns", "foo=bar"),
        CliError,
        "^pathlearn: error: --columns: unknown key 'foo'",
    ),
    (
        "cli identify columns empty name",
        lambda: cli("identify", f("log_named.csv"), "-o", f("m.npz"), "--columns", "command=a||b"),
        CliError,
        r"--columns\['command'\]\[1\]: expected a column name",
    ),
    ("cli identify columns spec", lambda: cli("identify", f("log.csv"), "-o", f("m.npz"), "--columns", "time"), CliError, "--columns: expected items key=name"),
    ("cli identify jitter", lambda: cli("identify", f("log_jitter.csv"), "-o", f("m.npz")), CliError, named("log_jitter.csv") + "line 12, column 'time'"),
    (
        "cli identify period",
        lambda: cli("identify", f("log.csv"), "-o", f("m.npz"), "--period", "0.012"),
        CliError,
        "--period: expected a positive integer multiple of the log period 0.008 s",
    ),
    (
        "cli identify too short",  # 40 samples: the default search fits (n_t + n_g up to 20), 20 taps do not
        lambda: cli("identify", f("log.csv"), "-o", f("m.npz"), "--max-n-g", "20"),
        CliError,
        named("log.csv") + r"too few samples .*\(--max-n-t, --max-n-g\)",
    ),
    ("cli identify period huge", lambda: cli("identify", f("log.csv"), "-o", f("m.npz"), "--period", "1e308"), CliError, "--period: expected .* at most"),
    ("cli identify n_g", lambda: cli("identify", f("log.csv"), "-o", f("m.npz"), "--n-g", "0"), CliError, "--n-g: expected an integer >= 1, got 0"),
    ("cli identify n_t", lambda: cli("identify", f("log.csv"), "-o", f("m.npz"), "--n-t", "-2"), CliError, "--n-t: expected an integer >= 0, got -2"),
    ("cli identify n_g text", lambda: cli("identify", f("log.csv"), "-o", f("m.npz"), "--n-g", "five"), CliError, "--n-g: invalid int value: 'five'"),
    ("cli identify out folder missing", lambda: cli("identify", f("log.csv"), "-o", f("no/m.npz")), CliError, "-o: the folder .*no of .*m.npz does not exist"),
    ("cli identify out under a file", lambda: cli("identify", f("log.csv"), "-o", f("afile/m.npz")), CliError, "-o: .*afile is a file, not a folder"),
    ("cli identify out exists", lambda: cli("identify", f("log.csv"), "-o", f("existing")), CliError, "-o: .*existing.npz exists; use --force"),
    (
        "cli learn missing",
        lambda: cli("learn", f("none.csv"), "--robot", f("robot.toml"), "--model", f("model.npz"), "-o", f("l.npz")),
        CliError,
        "path: no such file: .*none.csv",
    ),
    (
        "cli learn robot missing",
        lambda: cli("learn", f("path.csv"), "--robot", f("none.toml"), "--model", f("model.npz"), "-o", f("l.npz")),
        CliError,
        "--robot: no such file",
    ),
    (
        "cli learn model missing",
        lambda: cli("learn", f("path.csv"), "--robot", f("robot.toml"), "--model", f("none.npz"), "-o", f("l.npz")),
        CliError,
        "--model: no such file",
    ),
    (
        "cli learn model not a model",
        lambda: cli("learn", f("path.csv"), "--robot", f("robot.toml"), "--model", f("ff.npz"), "-o", f("l.npz")),
        CliError,
        named("ff.npz"),
    ),
    (
        "cli learn model period",
        lambda: cli("learn", f("path.csv"), "--robot", f("robot.toml"), "--model", f("model_4ms.npz"), "-o", f("l.npz")),
        CliError,
        "--model: .*model_4ms.npz: identified from commands every 4 ms, the robot's period is 8 ms",
    ),
    (
        "cli learn degrees as radians",
        lambda: cli("learn", f("path_deg.csv"), "--robot", f("robot.toml"), "--model", f("model.npz"), "-o", f("l.npz")),
        CliError,
        named("path_deg.csv") + r"the path: joint 2 \(column q_2\) at time 0 s is 20 rad, above position_max .*; in degrees .* use --degrees",
    ),
    (
        "cli learn columns",
        lambda: cli("learn", f("nojoints.csv"), "--robot", f("robot.toml"), "--model", f("model.npz"), "-o", f("l.npz")),
        CliError,
        named("nojoints.csv") + "expected a joint path",
    ),
    (
        "cli learn max deviation",
        lambda: cli("learn", f("path.csv"), "--robot", f("robot.toml"), "--model", f("model.npz"), "-o", f("l.npz"), "--max-deviation", "-1"),
        CliError,
        "^pathlearn: error: --max-deviation: expected a finite number > 0, got -1.0$",
    ),
    (
        "cli learn max deviation nan",
        lambda: cli("learn", f("path.csv"), "--robot", f("robot.toml"), "--model", f("model.npz"), "-o", f("l.npz"), "--max-deviation", "nan"),
        CliError,
        "^pathlearn: error: --max-deviation: expected a finite number > 0, got nan$",
    ),
    (
        "cli learn commands unwritable",
        lambda: cli("learn", f("path.csv"), "--robot", f("robot.toml"), "--model", f("model.npz"), "-o", f("l.npz"), "--commands", "/proc/c.csv"),
        CliError,
        "--commands: cannot write into /proc",
    ),
    (
        "cli learn out exists",
        lambda: cli("learn", f("path.csv"), "--robot", f("robot.toml"), "--model", f("model.npz"), "-o", f("existing.npz")),
        CliError,
        "-o: .*existing.npz exists; use --force",
    ),
    (
        "cli learn out folder missing",
        lambda: cli("learn", f("path.csv"), "--robot", f("robot.toml"), "--model", f("model.npz"), "-o", f("no/l.csv")),
        CliError,
        "-o: the folder",
    ),
    (
        "cli learn log under a file",
        lambda: cli("learn", f("path.csv"), "--robot", f("robot.toml"), "--model", f("model.npz"), "-o", f("l.npz"), "--log", f("afile/log.csv")),
        CliError,
        "--log: .*afile' is a file, not a folder",
    ),
    (
        "cli fit path missing",
        lambda: cli("fit", f("none.csv"), f("motion.csv"), "--model", f("model.npz"), "-o", f("ff_out.npz")),
        CliError,
        "path: no such file: .*none.csv",
    ),
    (
        "cli fit learned missing",
        lambda: cli("fit", f("path.csv"), f("none.csv"), "--model", f("model.npz"), "-o", f("ff_out.npz")),
        CliError,
        "learned: no such file: .*none.csv",
    ),
    (
        "cli fit model missing",
        lambda: cli("fit", f("path.csv"), f("motion.csv"), "--model", f("none.npz"), "-o", f("ff_out.npz")),
        CliError,
        "--model: no such file",
    ),
    (
        "cli fit pairs",
        lambda: cli("fit", f("path.csv"), "--model", f("model.npz"), "-o", f("ff_out.npz")),
        CliError,
        "expected pairs PATH LEARNED, got 1 file name",
    ),
    (
        "cli fit model period",
        lambda: cli("fit", f("path.csv"), f("motion.csv"), "--model", f("model.npz"), "--robot", f("fast.toml"), "-o", f("ff_out.npz")),
        CliError,
        "--model: .*model.npz: identified from commands every 8 ms, the robot's period is 4 ms",
    ),
    (
        "cli fit learned not a result",
        lambda: cli("fit", f("path.csv"), f("model.npz"), "--model", f("model.npz"), "-o", f("ff_out.npz")),
        CliError,
        named("model.npz") + "expected a pathlearn.LearnResult file",
    ),
    (
        "cli fit learned period",
        lambda: cli("fit", f("path.csv"), f("motion_4ms.csv"), "--model", f("model.npz"), "-o", f("ff_out.npz")),
        CliError,
        named("motion_4ms.csv") + "commands every 4 ms, the model's command period is 8 ms",
    ),
    (
        "cli fit learned columns",
        lambda: cli("fit", f("path.csv"), f("path.csv"), "--model", f("model.npz"), "-o", f("ff_out.npz")),
        CliError,
        named("path.csv") + "no column 'command_1'",
    ),
    (
        "cli fit learned joints",
        lambda: cli("fit", f("path.csv"), f("five.csv"), "--model", f("model.npz"), "-o", f("ff_out.npz")),
        CliError,
        named("five.csv") + r"\(40, 5\) commands",
    ),
    (
        "cli fit learned for another path",
        lambda: cli("fit", f("path.csv"), f("learned_other.npz"), "--model", f("model.npz"), "-o", f("ff_out.npz")),
        CliError,
        named("learned_other.npz") + r"learned another path than .*path.csv: .* differs from it by up to 0.01 rad \(time [\d.]+ s, joint 2\)",
    ),
    (
        "cli fit n_w",
        lambda: cli("fit", f("path.csv"), f("motion.csv"), "--model", f("model.npz"), "-o", f("ff_out.npz"), "--n-w", "0"),
        CliError,
        "^pathlearn: error: --n-w: expected an integer >= 1, got 0$",
    ),
    (
        "cli fit prior std",
        lambda: cli("fit", f("path.csv"), f("motion.csv"), "--model", f("model.npz"), "-o", f("ff_out.npz"), "--prior-std", "nan"),
        CliError,
        "^pathlearn: error: --prior-std: expected a finite number > 0, got nan$",
    ),
    (
        "cli fit out exists",
        lambda: cli("fit", f("path.csv"), f("motion.csv"), "--model", f("model.npz"), "-o", f("existing.npz")),
        CliError,
        "-o: .*existing.npz exists; use --force",
    ),
    (
        "cli fit out under a file",
        lambda: cli("fit", f("path.csv"), f("motion.csv"), "--model", f("model.npz"), "-o", f("afile/ff.npz")),
        CliError,
        "-o: .*afile is a file, not a folder",
    ),
    (
        "cli apply missing",
        lambda: cli("apply", f("none.csv"), "--ff", f("ff.npz"), "--robot", f("robot.toml"), "-o", f("c.csv")),
        CliError,
        "path: no such file: .*none.csv",
    ),
    (
        "cli apply ff missing",
        lambda: cli("apply", f("path.csv"), "--ff", f("none.npz"), "--robot", f("robot.toml"), "-o", f("c.csv")),
        CliError,
        "--ff: no such file",
    ),
    (
        "cli apply ff not a filter",
        lambda: cli("apply", f("path.csv"), "--ff", f("model.npz"), "--robot", f("robot.toml"), "-o", f("c.csv")),
        CliError,
        named("model.npz"),
    ),
    (
        "cli apply ff a robot file",
        lambda: cli("apply", f("path.csv"), "--ff", f("robot.toml"), "--robot", f("robot.toml"), "-o", f("c.csv")),
        CliError,
        named("robot.toml") + "not a readable pathlearn .npz file",
    ),
    (
        "cli apply ff missing without suffix",
        lambda: cli("apply", f("path.csv"), "--ff", f("none"), "--robot", f("robot.toml"), "-o", f("c.csv")),
        CliError,
        "--ff: no such file: '.*none'$",
    ),
    (
        "cli apply robot missing",
        lambda: cli("apply", f("path.csv"), "--ff", f("ff.npz"), "--robot", f("none.toml"), "-o", f("c.csv")),
        CliError,
        "--robot: no such file",
    ),
    (
        "cli apply ff period",
        lambda: cli("apply", f("path.csv"), "--ff", f("ff_4ms.npz"), "--robot", f("robot.toml"), "-o", f("c.csv")),
        CliError,
        "--ff: .*ff_4ms.npz: fitted to commands every 4 ms, the robot's period is 8 ms",
    ),
    (
        "cli apply degrees as radians",
        lambda: cli("apply", f("path_deg.csv"), "--ff", f("ff.npz"), "--robot", f("robot.toml"), "-o", f("c.csv")),
        CliError,
        named("path_deg.csv") + r"the path: joint 2 \(column q_2\) at time 0 s is 20 rad.*; in degrees .* use --degrees",
    ),
    (
        "cli apply commands not a path",
        lambda: cli("apply", f("motion.csv"), "--ff", f("ff.npz"), "--robot", f("robot.toml"), "-o", f("c.csv")),
        CliError,
        named("motion.csv") + "expected a joint path",
    ),
    (
        "cli apply out unwritable",
        lambda: cli("apply", f("path.csv"), "--ff", f("ff.npz"), "--robot", f("robot.toml"), "-o", "/proc/c.csv"),
        CliError,
        "-o: cannot write into /proc",
    ),
    (
        "cli apply out exists",
        lambda: cli("apply", f("path.csv"), "--ff", f("ff.npz"), "--robot", f("robot.toml"), "-o", f("existing.csv")),
        CliError,
        "-o: .*existing.csv exists; use --force",
    ),
    (
        "cli apply out folder missing",
        lambda: cli("apply", f("path.csv"), "--ff", f("ff.npz"), "--robot", f("robot.toml"), "-o", f("no/c.csv")),
        CliError,
        "-o: the folder",
    ),
    (
        "cli apply out under a file",
        lambda: cli("apply", f("path.csv"), "--ff", f("ff.npz"), "--robot", f("robot.toml"), "-o", f("afile/c.csv")),
        CliError,
        "-o: .*afile' is a file, not a folder",
    ),
    (
        "cli evaluate missing",
        lambda: cli("evaluate", f("none.csv"), "--path", f("path.csv"), "--robot", f("robot.toml")),
        CliError,
        "log: no such file: .*none.csv",
    ),
    (
        "cli evaluate path missing",
        lambda: cli("evaluate", f("log.csv"), "--path", f("none.csv"), "--robot", f("robot.toml")),
        CliError,
        "--path: no such file: .*none.csv",
    ),
    (
        "cli evaluate robot missing",
        lambda: cli("evaluate", f("log.csv"), "--path", f("path.csv"), "--robot", f("none.toml")),
        CliError,
        "--robot: no such file",
    ),
    (
        "cli evaluate columns",
        lambda: cli("evaluate", f("motion.csv"), "--path", f("path.csv"), "--robot", f("robot.toml")),
        CliError,
        named("motion.csv") + "no column 'measured_1'",
    ),
    (
        "cli evaluate period",
        lambda: cli("evaluate", f("log_4ms.csv"), "--path", f("path.csv"), "--robot", f("robot.toml")),
        CliError,
        named("log_4ms.csv") + "rows every 4 ms, the robot's period is 8 ms",
    ),
    (
        "cli evaluate jitter",
        lambda: cli("evaluate", f("log_jitter.csv"), "--path", f("path.csv"), "--robot", f("robot.toml")),
        CliError,
        named("log_jitter.csv") + "line 12, column 'time'",
    ),
    (
        "cli evaluate degrees as radians",
        lambda: cli("evaluate", f("log_deg.csv"), "--path", f("path.csv"), "--robot", f("robot.toml")),
        CliError,
        named("log_deg.csv") + r"data row 1, column measured_2 is 20 rad, more than 0.05 rad outside the position limits .*use --degrees",
    ),
    (
        "cli evaluate path shape",
        lambda: cli("evaluate", f("log.csv"), "--path", f("motion.csv"), "--robot", f("robot.toml")),
        CliError,
        named("motion.csv") + "expected a joint path",
    ),
    (
        "cli evaluate out under a file",
        lambda: cli("evaluate", f("log.csv"), "--path", f("path.csv"), "--robot", f("robot.toml"), "--out", f("afile/e")),
        CliError,
        "--out: .*afile is a file, not a folder",
    ),
    (
        "cli evaluate out exists",
        lambda: cli("evaluate", f("log.csv"), "--path", f("path.csv"), "--robot", f("robot.toml"), "--out", f("evaluated")),
        CliError,
        "--out: .*evaluated holds errors.json; use --force",
    ),
]


def _arrays(value):
    """Every ndarray inside ``value`` (lists, tuples, dicts, dataclass-like objects not descended)."""
    if isinstance(value, np.ndarray):
        yield value
    elif isinstance(value, (list, tuple)):
        for v in value:
            yield from _arrays(v)
    elif isinstance(value, dict):
        for v in value.values():
            yield from _arrays(v)


@pytest.mark.parametrize(("make", "error", "match"), [pytest.param(m, e, x, id=i) for i, m, e, x in CASES])
def test_bad_input_is_refused_clearly_and_left_alone(make, error, match):
    fn, args, kwargs = make()
    inputs = list(_arrays(args)) + list(_arrays(kwargs))
    before = [copy.deepcopy(a) for a in inputs]
    with pytest.raises(error, match=match):
        fn(*args, **kwargs)
    for a, b in zip(inputs, before):
        np.testing.assert_array_equal(a, b)
        assert type(a) is type(b) and getattr(a, "dt", None) == getattr(b, "dt", None)


def test_the_sweep_covers_every_public_entry_point():
    assert len(CASES) >= 80
    assert len({i for i, *_ in CASES}) == len(CASES)
    verbs = {i.split()[1] for i, *_ in CASES if i.startswith("cli ")}
    assert verbs >= {"excitation", "execute", "identify", "learn", "fit", "apply", "evaluate", "study"}  # every verb that reads files
