"""What :func:`pathlearn.learn_path` returns: every run, a record per iteration, the best commands."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .._validation import readonly
from ..interfaces import Run
from ..metrics import PathErrors

__all__ = ["LearnResult", "Iteration", "Update"]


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
        acceptance compares
    joint_mean, joint_max : (n_joints,) rad, mean and largest ``|q_des - measured|``
    limited : tuple of str, what was done to respect the limits and ``max_deviation`` (empty if
        nothing)
    update : Update or None (for index 0)
    cartesian : PathErrors or None, Cartesian errors of the measured positions when kinematics
        are known
    """

    index: int
    accepted: bool
    criterion: float
    joint_mean: np.ndarray
    joint_max: np.ndarray
    limited: tuple[str, ...]
    update: Update | None
    cartesian: PathErrors | None

    def __post_init__(self):
        object.__setattr__(self, "joint_mean", readonly(self.joint_mean))
        object.__setattr__(self, "joint_max", readonly(self.joint_max))
        object.__setattr__(self, "limited", tuple(self.limited))


@dataclass(frozen=True, eq=False)
class LearnResult:
    """The outcome of path learning.

    Attributes
    ----------
    runs : tuple of Run, every execution in order (``runs[i]`` belongs to ``history[i]``)
    history : tuple of Iteration
    best_iteration : int, index of the run with the smallest criterion
    stop_reason : str, why learning ended
    """

    runs: tuple[Run, ...]
    history: tuple[Iteration, ...]
    best_iteration: int
    stop_reason: str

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
