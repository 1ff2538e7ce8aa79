"""Explicit resampling of paths and joint series to another period (never done implicitly), and
retiming (the same path run slower or faster at the same period)."""

from __future__ import annotations

import numpy as np
from scipy.interpolate import CubicSpline
from scipy.spatial.transform import Rotation, Slerp

from .._validation import as_positive, as_signal, carried_period, check_dt, check_samples
from ..errors import PeriodError
from ..interfaces import TimeSeries
from .path import Path

__all__ = ["resample", "retime"]


def _new_times(n_samples: int, source_dt: float, dt: float) -> np.ndarray:
    """Instants ``0, dt, 2 dt, ...`` (s) covering the source's span; the last one may lie up to
    one ``dt`` beyond its last sample, where the source is held at its end."""
    duration = (n_samples - 1) * source_dt
    n_new = check_samples("dt", int(np.ceil(duration / dt - 1e-9)) + 1, what=f"samples at dt = {dt:g} s")
    return np.minimum(np.arange(n_new) * dt, duration)


def resample(x, dt: float, *, source_dt: float | None = None):
    """``x`` sampled at another period ``dt`` (s).

    Positions (a :class:`Path`'s TCP positions, or joint angles) are interpolated by a cubic
    spline (not-a-knot ends) through the samples; orientations by spherical linear interpolation
    (slerp) between consecutive rotations. The new samples are ``0, dt, 2 dt, ...`` over the
    source's span; when the span is not a multiple of ``dt`` the last new sample lies after the
    source's end and takes its last value (paths end at rest).

    Parameters
    ----------
    x : Path, or (n_samples, n_joints) array
        A :class:`~pathlearn.TimeSeries` carries its own period; a bare array needs
        ``source_dt``.
    dt : float, s, the new period
    source_dt : float, s, optional, the period of a bare array (must match a carried one)

    Returns
    -------
    Path (for a Path) or TimeSeries ``(n_new, n_joints)`` at ``dt``.
    """
    dt = check_dt("dt", dt)
    if isinstance(x, Path):
        if source_dt is not None and abs(check_dt("source_dt", source_dt) - x.dt) > 1e-9 * x.dt:
            raise PeriodError(f"source_dt: {source_dt:g} s, but the path is sampled every {x.dt:g} s")
        t_old = np.arange(x.n_samples) * x.dt
        t_new = _new_times(x.n_samples, x.dt, dt)
        position = CubicSpline(t_old, x.position, axis=0)(t_new)
        rotation = Slerp(t_old, Rotation.from_matrix(x.rotation))(t_new).as_matrix()
        return Path(dt=dt, position=position, rotation=rotation, name=x.name)
    carried = carried_period(x)
    if source_dt is not None:
        source = check_dt("source_dt", source_dt)
    elif carried is not None:
        source = carried
    else:
        raise ValueError("source_dt: expected the period (s) of a bare array, got None (or pass a TimeSeries or a Path)")
    if carried is not None and abs(carried - source) > 1e-9 * source:
        raise PeriodError(f"source_dt: {source:g} s, but x carries the period {carried:g} s")
    q = as_signal("x", x, min_samples=2)
    t_new = _new_times(q.shape[0], source, dt)
    return TimeSeries(CubicSpline(np.arange(q.shape[0]) * source, q, axis=0)(t_new), dt)


def retime(x, speed_scale: float):
    """The same path run at ``speed_scale`` times its speed, sampled at its own period.

    The time axis is stretched by ``1 / speed_scale`` (``speed_scale < 1``: slower and longer;
    :attr:`pathlearn.LearnResult.speed_scale` says how much slower a path must run for its
    learned commands to fit the robot's speed and acceleration limits), then the path is
    resampled at its period as :func:`resample` does: the positions through a cubic spline, the
    orientations by slerp, the last sample held where the new span is not a whole number of
    periods. Speeds scale by ``speed_scale``, accelerations by ``speed_scale²``; the geometry
    (the positions visited) stays.

    Parameters
    ----------
    x : Path, or (n_samples, n_joints) TimeSeries
        A Cartesian path, or joint angles that carry their period (e.g. from
        :func:`~pathlearn.paths.to_joints`).
    speed_scale : float, > 0

    Returns
    -------
    Path (for a Path) or TimeSeries ``(n_new, n_joints)`` at the same period, where
    ``n_new = ceil((n_samples - 1) / speed_scale) + 1``.

    Examples
    --------
    >>> learned = pl.learn_path(robot, q_des, model)  # doctest: +SKIP
    >>> if learned.speed_scale < 1:  # doctest: +SKIP
    ...     q_des = pl.paths.retime(q_des, learned.speed_scale)
    ...     learned = pl.learn_path(robot, q_des, model)
    """
    scale = as_positive("speed_scale", speed_scale)
    if isinstance(x, Path):
        return resample(Path(dt=x.dt / scale, position=x.position, rotation=x.rotation, name=x.name), x.dt)
    dt = carried_period(x)
    if dt is None:
        raise ValueError("x: expected a Path or a TimeSeries carrying its period, got a bare array (wrap it: pathlearn.TimeSeries(q, dt))")
    return resample(np.asarray(x), dt, source_dt=dt / scale)
