"""Exceptions raised by pathlearn; each subclasses the built-in a caller would expect."""


class ShapeError(ValueError):
    """An array has the wrong number of dimensions, samples or joints."""


class NonFiniteError(ValueError):
    """An array holds NaN or inf."""


class LimitError(ValueError):
    """A command or path leaves the robot's position, speed or acceleration limits.

    Attributes
    ----------
    sample, joint : int or None
        Where (both from 0) :meth:`pathlearn.JointLimits.check` found the first violation: the
        sample outside the position limits, or the last sample of the speed or acceleration
        that is too high; None where the error names no single sample.
    """

    def __init__(self, *args, sample: int | None = None, joint: int | None = None):
        super().__init__(*args)
        self.sample = sample
        self.joint = joint


class ExcitationError(ValueError):
    """Identification data do not excite the plant enough to estimate a model."""


class NotFittedError(RuntimeError):
    """A learned object is used before ``fit`` was called."""


class PeriodError(ValueError):
    """A series sampled at one period is given where another period is expected."""


class FormatError(ValueError):
    """A file (model, filter, robot description, log) is not what its loader expects."""
