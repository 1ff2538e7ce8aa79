"""External measurements of the tool brought onto the controller's clock, and what they see at rest.

:func:`align` estimates how a :class:`pathlearn.TcpMeasurement`'s clock maps onto a run's
(offset and drift, from the motion the sensor and the encoders both saw) and resamples the
measurement at the run's rows, as a :class:`TcpAlignment`. :func:`static_deflection` measures the
gears' deflection at the rests of a calibration run (:func:`calibration_motion` through
:func:`calibration_poses`), as a :class:`StaticDeflection` for ``Feedforward.fit(..., deflection=)``.
"""

from .align import TcpAlignment, align
from .static import StaticDeflection, calibration_motion, calibration_poses, static_deflection

__all__ = ["StaticDeflection", "TcpAlignment", "align", "calibration_motion", "calibration_poses", "static_deflection"]
