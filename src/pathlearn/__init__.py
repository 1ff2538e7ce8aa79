"""pathlearn: learning to improve the path accuracy of position-controlled robots.

Implements Lange & Hirzinger (1994): identify a coarse per-joint model from commands and
measured positions, learn the commands for a given path with an O(N) inverse Kalman filter,
and train a linear feedforward filter that corrects untrained paths online.

Sub-packages load on first use, so ``import pathlearn`` stays fast and does not compile the
simulator until it is needed.
"""

from importlib import import_module

from .errors import ExcitationError, FormatError, LimitError, NonFiniteError, NotFittedError, PeriodError, ShapeError
from .interfaces import JointLimits, PositionControlledRobot, Run, TcpMeasurement, TcpSensor, TimeSeries

__version__ = "0.1.0"

_SUBMODULES = {"sim", "paths", "metrics", "kinematics", "reports", "contact", "identification", "learning", "feedforward", "robots", "io", "sensing", "study"}
_LAZY = {
    "training_motion": "identification",
    "identify": "identification",
    "JointModels": "identification",
    "learn_path": "learning",
    "LearnResult": "learning",
    "Feedforward": "feedforward",
    "load_robot": "io",
}

__all__ = [
    "ExcitationError",
    "FormatError",
    "JointLimits",
    "LimitError",
    "NonFiniteError",
    "NotFittedError",
    "PeriodError",
    "PositionControlledRobot",
    "Run",
    "ShapeError",
    "TcpMeasurement",
    "TcpSensor",
    "TimeSeries",
    *sorted(_SUBMODULES),
    *sorted(_LAZY),
]


def __getattr__(name):
    if name in _SUBMODULES:
        return import_module(f".{name}", __name__)
    if name in _LAZY:
        return getattr(import_module(f".{_LAZY[name]}", __name__), name)
    raise AttributeError(f"module 'pathlearn' has no attribute {name!r}")


def __dir__():
    return __all__
