"""The one place where public inputs are converted and checked.

Every function returns a new float64 array (never a view the caller could see modified) or
raises an error that names the argument, what was expected and what came.
"""

from __future__ import annotations

import numpy as np

from .errors import NonFiniteError, PeriodError, ShapeError

#: Largest number of samples any series or path may have (about 2.2 hours at 1 ms, 22 hours at
#: 8 ms; 48 MB per joint column of float64): a request for more is refused before allocating.
MAX_SAMPLES = 10_000_000


def check_samples(name: str, n_samples: int, *, what: str = "samples") -> int:
    """Return ``n_samples`` if it is at most :data:`MAX_SAMPLES`, else raise ``ValueError``."""
    if n_samples > MAX_SAMPLES:
        raise ValueError(f"{name}: would need {n_samples:.3g} {what}, more than the maximum {MAX_SAMPLES:.0e} (pathlearn._validation.MAX_SAMPLES)")
    return int(n_samples)


def _numeric(name: str, value, expected: str) -> np.ndarray:
    """``value`` as a fresh float64 array; refuses strings, bools, complex and object values."""
    if isinstance(value, (str, bytes, bool, np.bool_)):
        raise ShapeError(f"{name}: expected {expected} of real numbers, got {type(value).__name__} {value!r}")
    try:
        probe = value if isinstance(value, np.ndarray) else np.asarray(value)
    except (TypeError, ValueError) as exc:  # ragged nested sequences
        raise ShapeError(f"{name}: expected {expected} of real numbers, got a ragged {type(value).__name__}") from exc
    kinds = {"b": "booleans", "c": "complex numbers", "U": "strings", "S": "bytes", "O": "Python objects", "M": "dates", "m": "time deltas", "V": "records"}
    if probe.dtype.kind in kinds:
        raise ShapeError(f"{name}: expected {expected} of real numbers, got {kinds[probe.dtype.kind]}")
    return np.array(probe, dtype=np.float64, copy=True, order="C")  # C order: one signature per compiled kernel


#: A rotation matrix is accepted when every element of ``R^T R - I`` is at most this in
#: magnitude and ``det R > 0`` (then ``|det R - 1| <= 1.5e-6`` too).
ROTATION_TOLERANCE = 1e-6
#: Rotations checked per chunk (bounds the temporaries to a few MB).
_ROTATION_CHUNK = 65_536


def as_rotation(name: str, value) -> np.ndarray:
    """One rotation matrix ``(3, 3)``, a fresh copy, checked like :func:`as_rotations`."""
    R = _numeric(name, value, "a rotation matrix (3, 3)")
    if R.shape != (3, 3):
        raise ShapeError(f"{name}: expected a rotation matrix of shape (3, 3), got shape {R.shape}")
    _check_rotations(name, R[None], 0, single=True)
    return R


def as_rotations(name: str, value, n_samples: int) -> np.ndarray:
    """Rotation matrices ``(n_samples, 3, 3)`` from ``value``, each finite and proper orthonormal.

    A single ``(3, 3)`` is broadcast to ``n_samples`` as a read-only view. A float64 array comes
    back as it is (never written, no copy). Raises ``ShapeError`` for the wrong shape or type,
    ``NonFiniteError`` and ``ValueError`` naming ``name`` and the first bad sample (counted from
    0): every element of ``R^T R - I`` must be within :data:`ROTATION_TOLERANCE` and ``det R``
    positive.
    """
    if isinstance(value, np.ndarray) and value.dtype.kind in "fiu":
        R = np.asarray(value, dtype=np.float64)
    else:
        R = _numeric(name, value, "rotation matrices")
    if R.shape == (3, 3):
        return np.broadcast_to(as_rotation(name, R), (n_samples, 3, 3))
    if R.shape != (n_samples, 3, 3):
        raise ShapeError(f"{name}: expected shape (3, 3) or ({n_samples}, 3, 3), got {R.shape}")
    for lo in range(0, n_samples, _ROTATION_CHUNK):
        _check_rotations(name, R[lo : lo + _ROTATION_CHUNK], lo, single=False)
    return R


def _check_rotations(name: str, R: np.ndarray, offset: int, *, single: bool) -> None:
    """Raise naming the first sample of ``R`` (b, 3, 3) (sample ``offset`` first) that is no rotation."""
    where = name if single else f"{name}: sample {{k}}"
    finite = np.isfinite(R).all(axis=(1, 2))
    if not finite.all():
        k = int(np.argmin(finite))
        i, j = np.argwhere(~np.isfinite(R[k]))[0]
        raise NonFiniteError(f"{where.format(k=k + offset)}: element [{i}, {j}] is {R[k, i, j]} (expected a finite rotation matrix)")
    gram = np.einsum("nji,njk->nik", R, R)
    gram[:, [0, 1, 2], [0, 1, 2]] -= 1.0
    error = np.abs(gram).max(axis=(1, 2))
    det = np.einsum("ni,ni->n", R[:, 0], np.cross(R[:, 1], R[:, 2]))
    bad = (error > ROTATION_TOLERANCE) | (det <= 0)
    if bad.any():
        k = int(np.argmax(bad))
        if error[k] > ROTATION_TOLERANCE:
            got = f"max |R^T R - I| = {error[k]:.3g}"
        else:
            got = f"det R = {det[k]:.6g} (a reflection)"
        raise ValueError(
            f"{where.format(k=k + offset)}: expected a rotation matrix (orthonormal to {ROTATION_TOLERANCE:g}, det +1), got {got}: {np.round(R[k], 4).tolist()}"
        )


def _first_bad(mask: np.ndarray) -> tuple[int, ...]:
    return tuple(int(i) for i in np.argwhere(mask)[0])


def _refuse_non_finite_entry(name: str, arr: np.ndarray, rows: str, columns: str) -> None:
    """Raise ``NonFiniteError`` naming the first NaN/inf entry of the 2-D ``arr`` by its row and
    column, e.g. "q: sample 3, joint 2 is nan"."""
    bad = ~np.isfinite(arr)
    if bad.any():
        i, k = _first_bad(bad)
        raise NonFiniteError(f"{name}: {rows} {i}, {columns} {k} is {arr[i, k]} (expected a finite number)")


def as_signal(
    name: str,
    value,
    *,
    n_joints: int | None = None,
    min_samples: int = 1,
    column: str = "joint",
) -> np.ndarray:
    """Return ``value`` as a fresh finite float64 array of shape ``(n_samples, n_joints)``.

    Raises ``ShapeError`` for the wrong ndim, joint count or too few samples and
    ``NonFiniteError`` naming the first NaN/inf sample and ``column`` (what a column is:
    ``"joint"``, or ``"coordinate"`` for positions (n, 3), ``"component"`` for wrenches).
    """
    arr = _numeric(name, value, "an array (n_samples, n_joints)")
    if arr.ndim != 2:
        expected = f"(n_samples, {n_joints})" if n_joints is not None else "(n_samples, n_joints)"
        raise ShapeError(f"{name}: expected a 2-D array of shape {expected}, got shape {arr.shape}")
    if n_joints is not None and arr.shape[1] != n_joints:
        raise ShapeError(f"{name}: expected {n_joints} {column}s (columns), got shape {arr.shape}")
    if arr.shape[0] < min_samples:
        raise ShapeError(f"{name}: expected at least {min_samples} samples (rows), got {arr.shape[0]}")
    _refuse_non_finite_entry(name, arr, "sample", column)
    return arr


def as_vector(name: str, value, *, size: int | None = None, item: str = "element") -> np.ndarray:
    """Return ``value`` as a fresh finite float64 1-D array, optionally of length ``size``.

    A scalar is broadcast to ``size`` when ``size`` is given. ``item`` names an entry in error
    messages (``"joint"`` for per-joint vectors).
    """
    arr = _numeric(name, value, "a vector")
    if arr.ndim == 0 and size is not None:
        arr = np.full(size, float(arr))
    if arr.ndim != 1:
        raise ShapeError(f"{name}: expected a 1-D array, got shape {arr.shape}")
    if size is not None and arr.shape[0] != size:
        raise ShapeError(f"{name}: expected {size} values, got {arr.shape[0]}")
    bad = ~np.isfinite(arr)
    if bad.any():
        (i,) = _first_bad(bad)
        raise NonFiniteError(f"{name}: {item} {i} is {arr[i]} (expected a finite number)")
    return arr


def as_table(name: str, value, *, rows: str, columns: str, n_rows: int | None = None, n_columns: str = "n_columns") -> np.ndarray:
    """Return ``value`` as a fresh finite float64 2-D array; errors name the entry by ``rows`` and
    ``columns`` (e.g. ``"joint"`` and ``"tap"``: "r: joint 2, tap 4 is nan") and the expected
    shape as ``(n_rows, n_columns)``."""
    expected = f"({n_rows if n_rows is not None else 'n_' + rows + 's'}, {n_columns})"
    arr = _numeric(name, value, f"an array {expected}")
    if arr.ndim != 2 or (n_rows is not None and arr.shape[0] != n_rows):
        raise ShapeError(f"{name}: expected an array of shape {expected}, got shape {arr.shape}")
    _refuse_non_finite_entry(name, arr, rows, columns)
    return arr


def _float(name: str, value, *, what: str, otherwise: str) -> float:
    """``value`` as a float (possibly not finite): strings, bools and complex numbers refused as
    not ``what``, anything ``float`` cannot convert as not ``otherwise``."""
    if isinstance(value, (str, bytes, bool, np.bool_, complex, np.complexfloating)):
        raise ValueError(f"{name}: expected {what}, got {value!r} ({type(value).__name__})")
    try:
        return float(value)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name}: expected {otherwise}, got {value!r}") from exc


def as_positive(name: str, value, *, allow_zero: bool = False) -> float:
    """Return ``value`` as a finite float that is > 0 (or >= 0 with ``allow_zero``)."""
    x = _float(name, value, what="a real number", otherwise="a number")
    if not np.isfinite(x) or x < 0 or (x == 0 and not allow_zero):
        bound = ">= 0" if allow_zero else "> 0"
        raise ValueError(f"{name}: expected a finite number {bound}, got {value!r}")
    return x


def as_real(name: str, value, *, unit: str = "") -> float:
    """Return ``value`` as a finite float of any sign; ``unit`` (e.g. ``"(s)"``) is quoted in the
    error messages. Strings, bools and complex numbers are refused."""
    what = f"a real number {unit}".rstrip()
    x = _float(name, value, what=what, otherwise=what)
    if not np.isfinite(x):
        raise ValueError(f"{name}: expected a finite number {unit}, got {value!r}".replace(" ,", ","))
    return x


def as_count(name: str, value, *, minimum: int = 0) -> int:
    """Return ``value`` as an int >= ``minimum``; bools and non-integral numbers are refused."""
    integral = isinstance(value, (int, np.integer)) and not isinstance(value, (bool, np.bool_))
    if not integral or int(value) < minimum:
        raise ValueError(f"{name}: expected an integer >= {minimum}, got {value!r}")
    return int(value)


def check_dt(name: str, dt, *, expected: float | None = None, rtol: float = 1e-9) -> float:
    """Return ``dt`` (s) as a positive float; if ``expected`` is given, it must match it."""
    dt = as_positive(name, dt)
    if expected is not None and abs(dt - expected) > rtol * expected:
        raise ValueError(f"{name}: expected a sample period of {expected} s, got {dt} s")
    return dt


def as_seed(name: str, value) -> int:
    """Return a seed for ``numpy.random.default_rng``: an int >= 0 (bools and strings refused)."""
    integral = isinstance(value, (int, np.integer)) and not isinstance(value, (bool, np.bool_))
    if not integral or int(value) < 0:
        raise ValueError(f"{name}: expected a seed, an integer >= 0, got {value!r}")
    return int(value)


def check_period(name: str, value, dt: float, *, owner: str) -> None:
    """Raise ``PeriodError`` if ``value`` carries a period (a ``TimeSeries``) other than ``dt`` (s).

    ``owner`` says whose period ``dt`` is, e.g. ``"robot.dt"``. A bare array passes (it is taken
    at ``dt``).
    """
    carried = carried_period(value)
    if carried is not None and abs(carried - dt) > 1e-9 * dt:
        raise PeriodError(
            f"{name}: sampled every {carried:g} s, but {owner} is {dt:g} s; resample it explicitly (pathlearn.paths.resample) or pass a series at {dt:g} s"
        )


def carried_period(value) -> float | None:
    """The period (s) an input carries (``TimeSeries.dt``), or None for a bare array."""
    return getattr(value, "dt", None) if isinstance(value, np.ndarray) else None


def readonly(arr: np.ndarray) -> np.ndarray:
    """Return a read-only copy of ``arr``."""
    out = np.array(arr, dtype=np.float64, copy=True)
    out.setflags(write=False)
    return out


def as_stride(name: str, period, dt: float, *, rtol: float = 1e-9) -> int:
    """Return ``period / dt`` for a ``period`` (s) that is a positive integer multiple of ``dt`` (s).

    ``None`` means ``period = dt`` (stride 1).
    """
    if period is None:
        return 1
    period = as_positive(name, period)
    ratio = period / dt
    if not ratio <= MAX_SAMPLES:  # also inf: round() would overflow
        raise ValueError(f"{name}: expected a positive integer multiple of dt = {dt} s, at most {MAX_SAMPLES:.0e} times it, got {period} s")
    stride = round(ratio)
    if stride < 1 or abs(stride * dt - period) > rtol * period:
        raise ValueError(f"{name}: expected a positive integer multiple of dt = {dt} s, got {period} s")
    return int(stride)
