"""External measurements of the tool centre point (a laser tracker, an optical probe).

The encoders see the motors; a :class:`TcpSensor` sees the tool, in the robot's base frame, on
its own clock. Learning from it (``pl.learn_path(..., sensor=...)``) learns the true error,
gear deflection included.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import numpy as np

from .._validation import as_signal, as_vector
from ..errors import ShapeError
from .robot import Run


@dataclass(frozen=True)
class TcpMeasurement:
    """Positions (and optionally orientations) of the TCP stamped with the sensor's clock.

    Attributes
    ----------
    time : (M,) s, strictly increasing, in the sensor's clock (its offset and rate against the
        controller's are unknown: :func:`pathlearn.sensing.align` estimates them)
    position : (M, 3) m, in the robot's base frame
    orientation : (M, 4) unit quaternions ``w, x, y, z`` (tool axes in the base frame), or None
        (a position-only sensor such as a laser tracker with a reflector)

    Rows the sensor lost (the line of sight broken) are simply absent: the times have gaps.
    """

    time: np.ndarray
    position: np.ndarray
    orientation: np.ndarray | None = None

    def __post_init__(self):
        time = as_vector("time", self.time)
        if time.size < 2:
            raise ShapeError(f"time: expected at least 2 measurements, got {time.size}")
        steps = np.diff(time)
        if np.any(steps <= 0):
            k = int(np.argmax(steps <= 0))
            raise ValueError(
                f"time: expected strictly increasing times, got {float(time[k])!r} s then {float(time[k + 1])!r} s at measurements {k} and {k + 1}"
            )
        position = as_signal("position", self.position, n_joints=3, column="coordinate")
        if position.shape[0] != time.size:
            raise ShapeError(f"position: expected {time.size} rows like time, got {position.shape[0]}")
        fields = {"time": time, "position": position}
        if self.orientation is not None:
            quat = as_signal("orientation", self.orientation, n_joints=4, column="component")
            if quat.shape[0] != time.size:
                raise ShapeError(f"orientation: expected {time.size} rows like time, got {quat.shape[0]}")
            norm = np.linalg.norm(quat, axis=1)
            bad = np.abs(norm - 1.0) > 1e-6
            if bad.any():
                k = int(np.argmax(bad))
                raise ValueError(f"orientation: expected unit quaternions (w, x, y, z), got norm {norm[k]:.6g} at measurement {k}")
            fields["orientation"] = quat
        for name, arr in fields.items():
            arr.setflags(write=False)
            object.__setattr__(self, name, arr)

    @property
    def n_samples(self) -> int:
        return int(self.time.size)


@runtime_checkable
class TcpSensor(Protocol):
    """Anything that measures the TCP during a run: ``measure(run) -> TcpMeasurement``.

    ``run`` is the :class:`~pathlearn.Run` just executed (a simulated sensor reads its true
    link-side motion; a real tracker's log reader ignores it or checks its duration).
    """

    def measure(self, run: Run) -> TcpMeasurement: ...
