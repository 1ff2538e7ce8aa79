"""Simulated robots implementing :class:`pathlearn.PositionControlledRobot`.

``ManutecR3`` is the embedded default (six axes, published parameters, compiled kernel);
``LinearPlant`` is a per-joint linear plant with known impulse response for testing numerics;
``LaserTracker`` a simulated laser tracker (a :class:`pathlearn.TcpSensor`) that measures a
simulated run's true TCP on its own clock. Each loads on first use.
"""

from importlib import import_module

_LAZY = {"ManutecR3": "manutec_r3", "ManutecR3Parameters": "parameters", "LinearPlant": "linear", "LaserTracker": "tracker"}
__all__ = sorted(_LAZY)


def __getattr__(name):
    if name in _LAZY:
        return getattr(import_module(f".{_LAZY[name]}", __name__), name)
    raise AttributeError(f"module 'pathlearn.sim' has no attribute {name!r}")


def __dir__():
    return __all__
