"""Keeping modified commands inside a robot's limits, locally and with a report.

Learned or feed-forward corrections add lead to a path, and with it speed and acceleration; a
path planned close to the limits then leaves them. Here the correction is clamped to a maximum
deviation and to the position limits, and where a speed or acceleration limit would be exceeded
the correction is reduced *locally* (halved, tapering back to the full correction along a
Gaussian of a few tens of milliseconds) until the commands fit. Every such action is described in the returned notes.
"""

from __future__ import annotations

import numpy as np
from scipy import ndimage, signal

from .._validation import as_signal, as_vector, check_dt, check_period
from ..errors import LimitError, ShapeError
from ..interfaces import JointLimits, TimeSeries

__all__ = ["within_limits", "Corrector"]

#: Local halvings tried before a joint keeps its base commands, and the width (command samples,
#: the standard deviation of a Gaussian) over which a local reduction tapers back to the full
#: correction: smooth enough that the taper itself adds little acceleration.
_HALVINGS, _TAPER = 20, 8.0


def _joints(mask: np.ndarray) -> list[int]:
    return sorted({int(j) for j in np.nonzero(mask)[1]})


class Corrector:
    """Makes ``nominal + correction`` commands feasible for fixed limits (used by ``learn_path``).

    Parameters
    ----------
    nominal : (N, n_joints) rad, the path the corrections are relative to
    limits : JointLimits
    dt : float, s, command period
    max_deviation : (n_joints,) rad or None, largest ``|correction|``
    q_cutoff : float Hz or None, zero-phase Butterworth low-pass applied to every correction
    from_rest : bool, the commands must start from rest (``JointLimits.check(..., from_rest=True)``)
    """

    def __init__(self, nominal, limits: JointLimits, dt: float, max_deviation=None, q_cutoff=None, *, from_rest: bool = False):
        self.nominal, self.limits, self.dt, self.max_dev = nominal, limits, dt, max_deviation
        self.from_rest = from_rest
        self.sos = None if q_cutoff is None else signal.butter(2, q_cutoff, fs=1.0 / dt, output="sos")

    def _build(self, correction):
        notes = []
        if self.sos is not None:
            correction = signal.sosfiltfilt(self.sos, correction, axis=0, padtype="constant")
        if self.max_dev is not None:
            over = np.abs(correction) > self.max_dev
            if over.any():
                notes.append(f"clamped {int(over.sum())} samples of joints {_joints(over)} to max_deviation")
                correction = np.clip(correction, -self.max_dev, self.max_dev)
        u = self.nominal + correction
        outside = (u < self.limits.position_min) | (u > self.limits.position_max)
        if outside.any():
            notes.append(f"clamped {int(outside.sum())} samples of joints {_joints(outside)} to the position limits")
            u = np.clip(u, self.limits.position_min, self.limits.position_max)
        return u, notes

    def make(self, base: np.ndarray, change: np.ndarray):
        """Commands ``base + change`` made feasible, ``base`` being feasible commands.

        Returns (commands, notes, bound), or (None, notes, bound) when no joint can move without
        leaving the limits; ``bound`` (n_joints,) bool marks the joints whose change was reduced
        or dropped for the speed/acceleration limits. A joint that still does not fit after the
        local halvings keeps ``base`` (the limits are per joint).
        """
        correction, local = base - self.nominal, np.ones_like(change)
        touched = np.zeros(change.shape, dtype=bool)
        notes = []
        for halving in range(_HALVINGS + 1):  # noqa: B007 (the count is reported after the loop)
            u, clamps = self._build(correction + local * change)
            bad = self.limits.violations(u, self.dt, from_rest=self.from_rest)
            if not bad.any():
                break
            touched |= bad
            spread = ndimage.maximum_filter1d(bad.astype(float), int(4 * _TAPER) + 1, axis=0)
            local *= 1.0 - 0.5 * ndimage.gaussian_filter1d(spread, _TAPER, axis=0, mode="nearest")
        else:
            stuck = np.asarray(bad.any(axis=0))
            local[:, stuck] = 0.0
            if not np.any(local * change):
                return None, [f"no step fits the speed/acceleration limits on joints {_joints(bad)}"], touched.any(axis=0)
            u, clamps = self._build(correction + local * change)
            notes.append(f"joints {_joints(stuck[None])} kept at the base commands: no step fits their speed/acceleration limits")
        if touched.any():
            rows = np.nonzero(touched.any(axis=1))[0]
            notes.append(
                f"correction reduced up to {2**halving}x near samples {rows.min()}-{rows.max()} of joints {_joints(touched)} for the speed/acceleration limits"
            )
        bound = touched.any(axis=0)
        try:  # the limits' own check decides
            return self.limits.check(u, self.dt, name="corrected commands", from_rest=self.from_rest), clamps + notes, bound
        except LimitError as err:
            return None, [str(err)], bound


def within_limits(nominal, commands, limits: JointLimits, dt: float, *, max_deviation=None, from_rest: bool = False) -> tuple[np.ndarray, tuple[str, ...]]:
    """Bring ``commands`` that correct a feasible ``nominal`` path inside ``limits``.

    For instance the output of :meth:`pathlearn.Feedforward.apply` for a path planned close to
    the acceleration limits: ``u, notes = within_limits(q, ff.apply(q), robot.limits, robot.dt)``.

    Parameters
    ----------
    nominal : (N, n_joints) rad, inside the limits
    commands : (N, n_joints) rad
    limits : JointLimits
    dt : float, s, command period (series that carry another period are refused)
    max_deviation : float or (n_joints,) rad, optional, largest allowed ``|commands - nominal|``
    from_rest : bool, the robot starts from rest at ``commands[0]`` and limits the acceleration
        into ``commands[1]`` too (a real controller's adapter: ``robot.starts_from_rest``); the
        nominal must then start from rest as well

    Returns
    -------
    commands : TimeSeries (N, n_joints) rad at ``dt``, passing ``limits.check``; equal to the input where nothing
        needed changing, and ``nominal`` on a joint whose correction cannot be made to fit at all
    notes : tuple of str, what was clamped, reduced or dropped (empty if nothing)

    Raises
    ------
    LimitError
        ``nominal`` itself outside the limits.
    """
    if not isinstance(limits, JointLimits):
        raise TypeError(f"limits: expected JointLimits, got {type(limits).__name__}")
    dt = check_dt("dt", dt)
    check_period("commands", commands, dt, owner="dt")
    if not isinstance(from_rest, bool):
        raise TypeError(f"from_rest: expected True or False, got {from_rest!r}")
    nominal = limits.check(nominal, dt, name="nominal", from_rest=from_rest)
    commands = as_signal("commands", commands, n_joints=limits.n_joints)
    if commands.shape != nominal.shape:
        raise ShapeError(f"commands: expected shape {nominal.shape} like nominal, got {commands.shape}")
    max_dev = None if max_deviation is None else as_vector("max_deviation", max_deviation, size=limits.n_joints, item="joint")
    if max_dev is not None and np.any(max_dev <= 0):
        raise ValueError(f"max_deviation: expected positive values, got {max_dev}")
    u, notes, _ = Corrector(nominal, limits, dt, max_dev, from_rest=from_rest).make(nominal, commands - nominal)
    return (TimeSeries(nominal if u is None else u, dt), tuple(notes))
