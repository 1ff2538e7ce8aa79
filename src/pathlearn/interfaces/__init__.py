"""How pathlearn reaches robots: the protocol, the run record, and (later) real-controller adapters."""

from .robot import JointLimits, PositionControlledRobot, Run
from .series import TimeSeries
from .tcp import TcpMeasurement, TcpSensor

__all__ = ["JointLimits", "PositionControlledRobot", "Run", "TcpMeasurement", "TcpSensor", "TimeSeries"]
