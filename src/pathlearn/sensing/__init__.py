"""External measurements of the tool brought onto the controller's clock.

:func:`align` estimates how a :class:`pathlearn.TcpMeasurement`'s clock maps onto a run's
(offset and drift, from the motion the sensor and the encoders both saw) and resamples the
measurement at the run's rows, as a :class:`TcpAlignment`.
"""

from .align import TcpAlignment, align

__all__ = ["TcpAlignment", "align"]
