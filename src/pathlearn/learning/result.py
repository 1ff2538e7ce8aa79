"""What :func:`pathlearn.learn_path` returns: every run, a record per iteration, the best commands."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .. import _npzfile
from .._validation import readonly
from ..interfaces import Run, TcpMeasurement
from ..metrics import PathErrors
from ..sensing import TcpAlignment

__all__ = ["LearnResult", "Iteration", "Update"]

#: 2: ``Iteration.actions`` and ``LearnResult.speed_scale`` (version 1 files read with none and 1.0).
#: 3: learning from a sensor: ``LearnResult.measurements``, ``Iteration.encoder_cartesian`` and
#: ``Iteration.alignment`` (older files read with none).
FORMAT_VERSION = 3
_FORMAT = "pathlearn.LearnResult"
#: The arrays of a Run a file may hold (``command`` and ``measured`` always).
_RUN_ARRAYS = ("command", "measured", "true", "wrench", "received", "latency", "late", "missed", "sequence")
_UPDATE_ARRAYS = ("noise_std", "prior_std", "smoothness", "step")
_ERROR_ARRAYS = ("joint", "pose", "path", "trailing")
_MEASUREMENT_ARRAYS = ("time", "position", "orientation")
_ALIGNMENT_ARRAYS = ("position", "valid", "orientation")
_ALIGNMENT_NUMBERS = ("offset", "drift", "residual_std")
_UNITS = {
    "command": "rad",
    "measured": "rad",
    "true": "rad",
    "wrench": "N, N m",
    "received": "s",
    "latency": "s",
    "dt": "s",
    "criterion": "1",
    "joint_mean": "rad",
    "joint_max": "rad",
    "cartesian": "rad (joint), m (pose, path, trailing)",
    "measurement": "s (time, the sensor's clock), m (position), quaternion w, x, y, z (orientation)",
    "alignment": "m (position), s (offset), 1 (drift), m (residual_std)",
}


@dataclass(frozen=True, eq=False)
class Update:
    """How one trial's commands were made from the best run, per joint ``(n_joints,)``.

    Attributes
    ----------
    noise_std : rad, noise level the errors were explained with (maximum evidence)
    prior_std : rad, prior standard deviation of the command changes
    smoothness : samples⁴ of the model period, strength of the curvature prior
    step : line-search factor the correction was scaled by (1: the full estimate)
    """

    noise_std: np.ndarray
    prior_std: np.ndarray
    smoothness: np.ndarray
    step: np.ndarray

    def __post_init__(self):
        for name in ("noise_std", "prior_std", "smoothness", "step"):
            object.__setattr__(self, name, readonly(getattr(self, name)))


@dataclass(frozen=True, eq=False)
class Iteration:
    """One execution during learning.

    Attributes
    ----------
    index : int, 0 for the run of the desired path itself
    accepted : bool, whether this run became the best so far
    criterion : float, ``sum_j mean(e_j²) / noise_std_j²`` (the model's noise levels), what
        acceptance compares; learned from a sensor, ``n_s mean(d²) / s² + sum_j mean(e_j²) /
        noise_std_j²`` over the ``n_s`` sensed joints' TCP distances ``d`` (m, what the sensor saw)
        and the joints it does not see (see :func:`~pathlearn.learn_path`)
    joint_mean, joint_max : (n_joints,) rad, mean and largest ``|q_des - measured|``
    limited : tuple of str, what was done to respect the limits and ``max_deviation`` (empty if
        nothing)
    update : Update or None (for index 0)
    cartesian : PathErrors or None, Cartesian errors of the measured positions when kinematics
        are known: with a sensor, of the positions it saw (and ``joint`` the errors learned from,
        the sensed error mapped onto the joints)
    actions : tuple of str, what the learner saw and did before this trial because a joint
        stalled above its noise level (its error did not fall, or the model explained little of
        it; whether the limits reduced its last correction): the prior searched afresh or the
        model refined from the runs so far (dead time, number of taps, how much of the error it
        explains) and the step reset, or that neither helped and the step it keeps; empty if
        nothing
    encoder_cartesian : PathErrors or None, with a sensor: the Cartesian errors the encoders see
        (what the run would report without it)
    alignment : pathlearn.sensing.TcpAlignment or None, with a sensor: its measurement of this
        run on the run's rows and clock
    """

    index: int
    accepted: bool
    criterion: float
    joint_mean: np.ndarray
    joint_max: np.ndarray
    limited: tuple[str, ...]
    update: Update | None
    cartesian: PathErrors | None
    actions: tuple[str, ...] = ()
    encoder_cartesian: PathErrors | None = None
    alignment: TcpAlignment | None = None

    def __post_init__(self):
        object.__setattr__(self, "joint_mean", readonly(self.joint_mean))
        object.__setattr__(self, "joint_max", readonly(self.joint_max))
        object.__setattr__(self, "limited", tuple(self.limited))
        object.__setattr__(self, "actions", tuple(self.actions))


@dataclass(frozen=True, eq=False)
class LearnResult:
    """The outcome of path learning.

    Attributes
    ----------
    runs : tuple of Run, every execution in order (``runs[i]`` belongs to ``history[i]``)
    history : tuple of Iteration
    best_iteration : int, index of the run with the smallest criterion
    stop_reason : str, why learning ended (and, in plain words, what holds a joint above its
        noise level: the joint limits, or an error no model explains)
    speed_scale : float, the speed scale at which the path's learned commands would fit the
        speed and acceleration limits when these held the learning back (< 1: run the path
        slower, e.g. ``pathlearn.paths.retime(path, learned.speed_scale)``, and learn it again);
        1.0 when the limits never bound a joint that ended above its noise level
    measurements : tuple of TcpMeasurement, learned from a sensor: its measurement of every run
        (``measurements[i]`` of ``runs[i]``), as it came; empty without a sensor
    """

    runs: tuple[Run, ...]
    history: tuple[Iteration, ...]
    best_iteration: int
    stop_reason: str
    speed_scale: float = 1.0
    measurements: tuple[TcpMeasurement, ...] = ()

    @property
    def sensed(self) -> bool:
        """Whether the path was learned from an external sensor's measurements."""
        return bool(self.measurements)

    @property
    def best_run(self) -> Run:
        return self.runs[self.best_iteration]

    @property
    def commands(self) -> np.ndarray:
        """(n_samples, n_joints) rad, read-only: the best commands executed."""
        return self.best_run.command

    @property
    def cartesian(self) -> tuple[PathErrors, ...]:
        """The Cartesian errors of every execution (``history[i].cartesian``); ``ValueError`` if
        the path was learned without kinematics."""
        errors = []
        for it in self.history:
            if it.cartesian is None:
                raise ValueError("cartesian: this path was learned without kinematics, so it has no Cartesian errors")
            errors.append(it.cartesian)
        return tuple(errors)

    @property
    def n_iterations(self) -> int:
        """Executions after the first one."""
        return len(self.runs) - 1

    def save(self, path) -> Path:
        """Write every run and the history to ``path`` (``.npz`` appended if missing): arrays plus
        JSON metadata, never pickle; nothing is left out. Returns the file path."""
        arrays: dict[str, np.ndarray] = {}
        runs = []
        for i, run in enumerate(self.runs):
            present = [name for name in _RUN_ARRAYS if getattr(run, name) is not None]
            arrays.update({f"run{i}_{name}": np.asarray(getattr(run, name)) for name in present})
            safety = [[int(row), action.kind, [int(j) for j in action.joints], list(action.reasons)] for row, action in run.safety]
            runs.append({"dt": run.dt, "arrays": present, "lead_in": run.lead_in, "safety": safety})
        history = []
        for i, it in enumerate(self.history):
            arrays[f"it{i}_joint_mean"] = np.asarray(it.joint_mean)
            arrays[f"it{i}_joint_max"] = np.asarray(it.joint_max)
            if it.update is not None:
                arrays.update({f"it{i}_update_{name}": np.asarray(getattr(it.update, name)) for name in _UPDATE_ARRAYS})
            for field in ("cartesian", "encoder_cartesian"):
                errors = getattr(it, field)
                if errors is not None:
                    arrays.update({f"it{i}_{field}_{name}": np.asarray(getattr(errors, name)) for name in _ERROR_ARRAYS})
            alignment = None
            if it.alignment is not None:
                present = [name for name in _ALIGNMENT_ARRAYS if getattr(it.alignment, name) is not None]
                arrays.update({f"it{i}_alignment_{name}": np.asarray(getattr(it.alignment, name)) for name in present})
                alignment = {"arrays": present, **{name: float(getattr(it.alignment, name)) for name in _ALIGNMENT_NUMBERS}}
            history.append(
                {
                    "index": it.index,
                    "accepted": bool(it.accepted),
                    "criterion": float(it.criterion),
                    "limited": list(it.limited),
                    "actions": list(it.actions),
                    "update": it.update is not None,
                    "cartesian": it.cartesian is not None,
                    "encoder_cartesian": it.encoder_cartesian is not None,
                    "alignment": alignment,
                }
            )
        measurements = []
        for i, m in enumerate(self.measurements):
            present = [name for name in _MEASUREMENT_ARRAYS if getattr(m, name) is not None]
            arrays.update({f"measurement{i}_{name}": np.asarray(getattr(m, name)) for name in present})
            measurements.append(present)
        meta = {
            "format": _FORMAT,
            "format_version": FORMAT_VERSION,
            "units": _UNITS,
            "best_iteration": self.best_iteration,
            "stop_reason": self.stop_reason,
            "speed_scale": float(self.speed_scale),
            "runs": runs,
            "history": history,
            "measurements": measurements,
        }
        return _npzfile.write(path, meta, arrays)

    @classmethod
    def load(cls, path) -> LearnResult:
        """Read a result written by :meth:`save`; the round trip is exact. Files of format
        version 1 (before ``actions`` and ``speed_scale``) read with no actions and scale 1.0,
        versions 1-2 without sensor measurements.
        ``path`` is read as given when it is a file, else with ``.npz`` appended.

        Raises ``FileNotFoundError`` for a missing file and :class:`~pathlearn.FormatError`
        (naming the file) for anything wrong in it.
        """
        from ..robots.safety import Action

        path, meta, data = _npzfile.read(path, _FORMAT, (1, FORMAT_VERSION))
        v1 = meta["format_version"] == 1
        before_sensors = meta["format_version"] < 3
        with _npzfile.reading(path):
            runs = []
            for i, r in enumerate(meta["runs"]):
                unknown = set(r["arrays"]) - set(_RUN_ARRAYS)
                if unknown or not {"command", "measured"} <= set(r["arrays"]):
                    raise ValueError(f"run {i} lists the arrays {r['arrays']}, expected command, measured and some of {list(_RUN_ARRAYS[2:])}")
                fields = {name: data[f"run{i}_{name}"] for name in r["arrays"]}
                safety = tuple(
                    (int(row), Action(str(kind), tuple(int(j) for j in joints), tuple(str(x) for x in reasons))) for row, kind, joints, reasons in r["safety"]
                )
                try:
                    runs.append(Run(dt=r["dt"], lead_in=r["lead_in"], safety=safety, **fields))
                except (TypeError, ValueError) as exc:
                    raise ValueError(f"run {i}: {exc}") from None
            history = []
            for i, h in enumerate(meta["history"]):
                update = Update(**{name: data[f"it{i}_update_{name}"] for name in _UPDATE_ARRAYS}) if h["update"] else None
                cartesian, encoders = (
                    PathErrors(**{name: data[f"it{i}_{field}_{name}"] for name in _ERROR_ARRAYS}) if h.get(field, False) else None
                    for field in ("cartesian", "encoder_cartesian")
                )
                alignment = None
                if not before_sensors and h["alignment"] is not None:
                    a = h["alignment"]
                    fields = {name: data[f"it{i}_alignment_{name}"] for name in a["arrays"]}
                    alignment = TcpAlignment(
                        position=fields["position"],
                        valid=fields["valid"],
                        orientation=fields.get("orientation"),
                        offset=float(a["offset"]),
                        drift=float(a["drift"]),
                        residual_std=float(a["residual_std"]),
                    )
                history.append(
                    Iteration(
                        index=int(h["index"]),
                        accepted=bool(h["accepted"]),
                        criterion=float(h["criterion"]),
                        joint_mean=data[f"it{i}_joint_mean"],
                        joint_max=data[f"it{i}_joint_max"],
                        limited=tuple(str(x) for x in h["limited"]),
                        update=update,
                        cartesian=cartesian,
                        actions=() if v1 else tuple(str(x) for x in h["actions"]),
                        encoder_cartesian=encoders,
                        alignment=alignment,
                    )
                )
            best = meta["best_iteration"]
            if len(runs) != len(history) or not runs:
                raise ValueError(f"{len(runs)} runs and {len(history)} iterations, expected as many of each and at least one")
            if not isinstance(best, int) or not 0 <= best < len(runs):
                raise ValueError(f"best_iteration: expected an integer in 0..{len(runs) - 1}, got {best!r}")
            speed_scale = 1.0 if v1 else meta["speed_scale"]
            if isinstance(speed_scale, bool) or not isinstance(speed_scale, (int, float)) or not 0 < speed_scale <= 1:
                raise ValueError(f"speed_scale: expected a number in (0, 1], got {speed_scale!r}")
            measurements: tuple[TcpMeasurement, ...] = ()
            if not before_sensors:
                measurements = tuple(
                    TcpMeasurement(**{name: data[f"measurement{i}_{name}"] for name in present}) for i, present in enumerate(meta["measurements"])
                )
                if measurements and len(measurements) != len(runs):
                    raise ValueError(f"{len(measurements)} sensor measurements for {len(runs)} runs, expected one per run")
            return cls(
                runs=tuple(runs),
                history=tuple(history),
                best_iteration=best,
                stop_reason=str(meta["stop_reason"]),
                speed_scale=float(speed_scale),
                measurements=measurements,
            )
