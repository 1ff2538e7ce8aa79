"""Sampled signals that carry their period: :class:`TimeSeries`.

A :class:`TimeSeries` is an ``numpy.ndarray`` (time along axis 0) with one extra attribute,
``dt`` (s). It works wherever an array is accepted, numpy functions included, and lets the
functions that execute, learn, fit or check a series compare its period with the robot's or
the model's instead of assuming one::

    >>> q = TimeSeries(np.zeros((100, 6)), dt=0.004)
    >>> (q + 0.1).dt, q[10:20].dt          # same sampling grid: the period stays
    (0.004, 0.004)
    >>> q[::2].dt is None, np.mean(q, axis=0).dt is None   # another grid or no time axis: dropped
    (True, True)

The rule: an operation keeps ``dt`` only when its result is provably sampled on the same grid:
elementwise arithmetic and matrix products whose rows are the series' samples, contiguous
forward row slices, column selections, copies, reductions along another axis than time
(``q.sum(axis=1)``, ``np.linalg.norm(e, axis=1)``: one value per sample), ``np.clip``,
``np.unwrap`` and a few more; and only when the result's axis 0 has the length of every series
in the operation (broadcasting one sample over many rows drops it). Every other operation
(strided, reversed or fancy row indexing, sorting along time, reshapes, transposes, reductions
over time, any other numpy function) returns a series with ``dt = None``, which public
functions treat like a bare array: taken at the robot's or model's period. Combining or
assigning series of different periods raises :class:`pathlearn.PeriodError`. Resampling is
explicit: :func:`pathlearn.paths.resample`.
"""

from __future__ import annotations

import numpy as np

from ..errors import PeriodError

__all__ = ["TimeSeries"]

#: numpy reductions that give one value per sample when reducing along another axis than 0.
_REDUCTIONS = {np.sum, np.mean, np.std, np.var, np.min, np.max, np.amin, np.amax, np.prod, np.any, np.all, np.linalg.norm}
#: numpy functions whose result lies on the input's sampling grid (time still along axis 0).
_SAME_GRID = {
    np.copy,
    np.cumsum,
    np.clip,
    np.round,
    np.around,
    np.abs,
    np.absolute,
    np.unwrap,
    np.where,
    np.nan_to_num,
    np.real,
    np.ascontiguousarray,
    np.asfortranarray,
    np.zeros_like,
    np.ones_like,
    np.empty_like,
    np.full_like,
}


def _periods(values) -> set:
    out = set()
    for v in values:
        if isinstance(v, TimeSeries) and v.dt is not None:
            out.add(v.dt)
        elif isinstance(v, (tuple, list)):
            out |= _periods(v)
    return out


def _plain(value):
    """``value`` with every TimeSeries in it (also inside lists and tuples) as a bare ndarray view."""
    if isinstance(value, TimeSeries):
        return value.view(np.ndarray)
    if isinstance(value, (tuple, list)):
        return type(value)(_plain(v) for v in value)
    return value


def _common_period(values, what: str) -> float | None:
    periods = _periods(values)
    if len(periods) > 1:
        a, b = sorted(periods)[:2]
        raise PeriodError(f"{what}: combines series sampled every {a} s and every {b} s; resample one first (pathlearn.paths.resample)")
    return periods.pop() if periods else None


def _lengths(values) -> set:
    """Lengths of axis 0 of the series among ``values`` that carry a period."""
    out = set()
    for v in values:
        if isinstance(v, TimeSeries) and v.dt is not None and v.ndim >= 1:
            out.add(v.shape[0])
        elif isinstance(v, (tuple, list)):
            out |= _lengths(v)
    return out


def _wrap(result, dt, lengths: set, out):
    """``result`` as TimeSeries carrying ``dt`` if its axis 0 is that of every series in the
    operation (``lengths``), else with ``dt = None``; scalars and the caller's ``out`` as they are."""
    if out is not None:  # the caller's own arrays, written in place
        return out[0] if isinstance(out, tuple) and len(out) == 1 else out
    if isinstance(result, tuple):
        return tuple(_wrap(r, dt, lengths, None) for r in result)
    if not isinstance(result, np.ndarray) or result.ndim == 0:
        return result
    wrapped = result.view(TimeSeries)
    wrapped.dt = dt if lengths == {result.shape[0]} else None
    return wrapped


def _keeps_grid(key, ndim: int) -> bool:
    """True if indexing with ``key`` leaves axis 0 whole or a contiguous, forward slice of it."""
    if not isinstance(key, tuple):
        key = (key,)
    if not key:
        return True
    first = key[0]
    if first is Ellipsis:
        return sum(k is not None for k in key[1:]) < ndim  # axis 0 not reached by the indices after ...
    return isinstance(first, slice) and first.step in (None, 1)


class TimeSeries(np.ndarray):
    """An array sampled every ``dt`` seconds along axis 0 (``dt = None``: period unknown).

    Parameters
    ----------
    values : array-like, time along axis 0
    dt : float, s, or None
    """

    dt: float | None

    def __new__(cls, values, dt: float | None):
        from .._validation import as_positive

        obj = np.asarray(values).view(cls)
        obj.dt = None if dt is None else as_positive("dt", dt)
        return obj

    def __array_finalize__(self, obj):
        # views and copies of the same shape keep the period; anything that changes axis 0 drops it
        dt = getattr(obj, "dt", None)
        same = isinstance(obj, np.ndarray) and self.ndim >= 1 and obj.ndim >= 1 and self.shape[0] == obj.shape[0]
        self.dt = dt if same else None

    def __getitem__(self, key):
        out = super().__getitem__(key)
        if isinstance(out, TimeSeries):
            out.dt = self.dt if (out.ndim >= 1 and _keeps_grid(key, self.ndim)) else None
        return out

    def __array_ufunc__(self, ufunc, method, *inputs, out=None, **kwargs):
        dt = _common_period(inputs + (out or ()), f"numpy.{ufunc.__name__}")
        if out is not None:
            kwargs["out"] = _plain(out)
        result = getattr(ufunc, method)(*_plain(inputs), **kwargs)
        if method in ("__call__", "accumulate"):
            keep = True  # elementwise (matmul included), or running along an axis
        elif method == "reduce":  # e.g. q.sum(axis=1): one value per sample, if axis 0 survives
            axis = kwargs.get("axis", 0)
            axes = axis if isinstance(axis, tuple) else (axis,)
            keep = None not in axes and not any(a in (0, -self.ndim) for a in axes)
        else:
            keep = False
        return _wrap(result, dt if keep else None, _lengths(inputs), out)

    def __array_function__(self, func, types, args, kwargs):
        dt = _common_period(list(args) + list(kwargs.values()), f"numpy.{func.__name__}")
        result = func(*_plain(args), **{k: _plain(v) for k, v in kwargs.items()})
        if func in _REDUCTIONS:  # one value per sample only along a given axis other than 0
            axis = kwargs.get("axis")
            axes = axis if isinstance(axis, tuple) else (axis,)
            keep = axis is not None and not any(a in (0, -self.ndim) for a in axes)
        else:
            keep = func in _SAME_GRID and not (func is np.where and len(args) + len(kwargs) == 1)  # where(cond) gives indices
        return _wrap(result, dt if keep else None, _lengths(list(args) + list(kwargs.values())), kwargs.get("out"))

    def __setitem__(self, key, value):
        dt = _periods([value])
        if self.dt is not None and dt and dt != {self.dt}:
            raise PeriodError(f"setitem: assigns a series sampled every {dt.pop()} s into one sampled every {self.dt} s; resample it first")
        super().__setitem__(key, value)

    def _axis0_reordered(self, name, axis, *args, **kwargs):
        """Run ``ndarray.name``; its result is off the grid when it works along axis 0."""
        out = getattr(np.ndarray, name)(self, axis, *args, **kwargs)
        along_time = axis is None or axis in (0, -self.ndim)
        if isinstance(out, TimeSeries) and along_time:
            out.dt = None
        return out, along_time

    def sort(self, axis=-1, kind=None, order=None):
        _, along_time = self._axis0_reordered("sort", axis, kind, order)
        if along_time:
            self.dt = None  # sorted in place: the rows are no longer in time order

    def partition(self, kth, axis=-1, kind="introselect", order=None):
        along_time = axis is None or axis in (0, -self.ndim)
        np.ndarray.partition(self, kth, axis, kind, order)
        if along_time:
            self.dt = None

    def argsort(self, axis=-1, kind=None, order=None):
        return self._axis0_reordered("argsort", axis, kind, order)[0]

    def argpartition(self, kth, axis=-1, kind="introselect", order=None):
        out = np.ndarray.argpartition(self, kth, axis, kind, order)
        if isinstance(out, TimeSeries) and (axis is None or axis in (0, -self.ndim)):
            out.dt = None
        return out

    def _regridded(self, name, *args, **kwargs):
        out = getattr(np.ndarray, name)(self, *args, **kwargs)
        if isinstance(out, TimeSeries):
            out.dt = None
        return out

    # methods that move or reshape axis 0: their results are not on the series' grid
    def transpose(self, *axes):
        return self._regridded("transpose", *axes)

    def swapaxes(self, axis1, axis2):
        return self._regridded("swapaxes", axis1, axis2)

    def reshape(self, *shape, **kwargs):
        out = self._regridded("reshape", *shape, **kwargs)
        if isinstance(out, TimeSeries) and out.shape == self.shape:
            out.dt = self.dt
        return out

    def ravel(self, order="C"):
        return self._regridded("ravel", order)

    def flatten(self, order="C"):
        return self._regridded("flatten", order)

    def repeat(self, repeats, axis=None):
        return self._regridded("repeat", repeats, axis)

    def take(self, indices, axis=None, out=None, mode="raise"):
        return self._regridded("take", indices, axis, out, mode)

    @property
    def T(self):
        return self.transpose()

    def __reduce__(self):
        constructor, args, state = super().__reduce__()
        return constructor, args, (state, self.dt)

    def __setstate__(self, state):
        base, self.dt = state
        super().__setstate__(base)

    def __repr__(self) -> str:
        return f"{np.asarray(self)!r} at dt={self.dt} s".replace("array(", "TimeSeries(", 1)
