"""Time alignment of an external TCP measurement with a run, and its resampling at the rows.

A sensor such as a laser tracker stamps its samples with its own clock: offset from the
controller's by an unknown amount (seconds, when the two were never synchronised) and running at
a slightly different rate (100-200 ppm is common: 0.7 ms over a 3.5 s path, 37 um at 375 mm/s
per 0.1 ms). :func:`align` estimates the map from the data alone, then resamples the measurement
at the run's rows ``k * run.dt``.

What it aligns on. The encoders share the controller's clock, so the encoder TCP
``P(t) = FK(run.measured)`` is the reference. The sensor sees the true TCP, which differs from it
by the gear deflection (about 1 mm on the simulated r3; pose dependent through gravity and
dynamic through inertia). A clock offset ``e`` shows as ``e v(t)`` (``v`` the TCP velocity);
while the TCP cruises ``v`` varies slowly and so does the deflection, and the two look alike:
only where the speed changes quickly (the starts and stops of motion, corners) do they differ.
The fine fit therefore models the sensor positions as

    p(tau) = P(t) + S(t) + K a(t) + noise,   t = (tau - offset) / (1 + drift)

with ``S`` a cubic spline in time with knots every ``knot_spacing`` seconds (the slowly varying
deflection, one per axis), ``a(t)`` the encoder TCP's acceleration and ``K`` a 3x3 matrix (the
part of the deflection that follows the acceleration at the starts and stops), and fits
``offset`` and ``drift`` by Gauss-Newton on the residual left after projecting out ``S`` and
``K a`` (variable projection). A coarse search first, the cross-correlation of the sensor's and
the encoders' TCP speeds over every lag, finds an offset of any size to within a sensor period.

Then each row ``k`` is estimated from the samples within ``window`` seconds around ``k * run.dt``
mapped into the sensor's clock: a local straight-line fit of the samples' residuals about the
fitted model (so the path's curvature costs nothing, and the noise averages down over the
samples: 15 um over about 8 samples of a 1 kHz tracker at 8 ms rows, a linear fit's intercept
at the centre is about 15/sqrt(8) um). Rows without enough samples on both sides (before the
sensor started, after it stopped, in a dropout) are not valid: NaN.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import sparse
from scipy.interpolate import BSpline, CubicSpline
from scipy.signal import fftconvolve, savgol_filter
from scipy.sparse.linalg import splu

from .._validation import as_count, as_positive, as_real
from ..errors import ShapeError
from ..interfaces import Run, TcpMeasurement
from ..interfaces.tcp import continuous_quaternions

__all__ = ["TcpAlignment", "align"]

#: s, span of the central differences that give the TCP speeds for the coarse search.
SPEED_SPAN = 0.02
#: Lowest normalised speed correlation (1: the sensor's and the encoders' TCP speed profiles
#: coincide over the whole run) that the coarse search accepts as the same motion.
MIN_CORRELATION = 0.5
#: Fewest sensor samples inside the run that the fine fit accepts.
MIN_FIT_SAMPLES = 100
#: m/s, the encoder TCP must move at least this fast somewhere for an alignment.
MIN_SPEED = 1e-3
#: A fitted clock drift beyond this (2000 ppm; trackers' and controllers' clocks differ by 1-200
#: ppm) is not a clock's: the run does not determine the drift, and the offset is fitted alone.
MAX_DRIFT = 2e-3
#: The sensed TCP's range of motion (its largest extent along an axis) may differ from the
#: encoders' by at most this factor either way (a unit mistake is a factor of 1000).
MAX_SPAN_RATIO = 10.0
#: m, ranges of motion are compared only when both exceed this (noise alone spans a fraction of it).
MIN_SPAN = 1e-3
#: m, a sensed TCP farther than this from the encoders' (the median over the rows) is in another
#: frame or unit: gears bend by millimetres, not centimetres.
MAX_TCP_DISTANCE = 0.05
#: s, the Gauss-Newton iterations stop when the clock moves by less than this anywhere.
TIME_TOLERANCE = 1e-10
#: Most Gauss-Newton iterations.
MAX_ITERATIONS = 30
#: s, span of the Savitzky-Golay smoothing (cubic) of the encoder TCP whose second derivative
#: is the acceleration regressor (the encoders are quantized: differentiated twice unsmoothed,
#: they are mostly noise).
ACCELERATION_SMOOTHING = 0.06


@dataclass(frozen=True)
class TcpAlignment:
    """A TCP measurement brought onto a run's rows (:func:`align`).

    Attributes
    ----------
    position : (N, 3) m, base frame, the TCP at the run's rows ``k * run.dt`` (controller clock);
        NaN where ``valid`` is False
    valid : (N,) bool, rows the sensor saw: enough samples on both sides of the row within the
        window, inside the recorded span, no dropout there
    offset : float, s, the estimated sensor clock at controller time 0
    drift : float, the estimated sensor clock rate minus 1 (200e-6: 200 ppm fast); sensor time
        ``tau = offset + (1 + drift) t`` for controller time ``t``
    residual_std : float, m, rms scatter of the sensor's samples about the local fits, per axis
        (its noise level, plus any motion faster than the window)
    orientation : (N, 4) unit quaternions ``w, x, y, z`` at the rows (NaN where not valid), or
        None when the measurement had no orientations
    """

    position: np.ndarray
    valid: np.ndarray
    offset: float
    drift: float
    residual_std: float
    orientation: np.ndarray | None = None

    def __post_init__(self):
        position = np.array(self.position, dtype=np.float64)
        if position.ndim != 2 or position.shape[1] != 3:
            raise ShapeError(f"position: expected shape (N, 3), got {position.shape}")
        valid = np.array(self.valid, dtype=bool)
        if valid.shape != (position.shape[0],):
            raise ShapeError(f"valid: expected shape ({position.shape[0]},) like position's rows, got {valid.shape}")
        for name, arr in (("position", position), ("valid", valid)):
            arr.setflags(write=False)
            object.__setattr__(self, name, arr)
        for name in ("offset", "drift", "residual_std"):
            object.__setattr__(self, name, float(getattr(self, name)))
        if self.orientation is not None:
            quat = np.array(self.orientation, dtype=np.float64)
            if quat.shape != (position.shape[0], 4):
                raise ShapeError(f"orientation: expected shape ({position.shape[0]}, 4), got {quat.shape}")
            quat.setflags(write=False)
            object.__setattr__(self, "orientation", quat)

    @property
    def n_valid(self) -> int:
        return int(self.valid.sum())

    def sensor_time(self, t) -> np.ndarray:
        """Sensor time (s) of controller times ``t`` (s): ``offset + (1 + drift) t``."""
        return self.offset + (1.0 + self.drift) * np.asarray(t, dtype=np.float64)

    def controller_time(self, tau) -> np.ndarray:
        """Controller time (s) of sensor times ``tau`` (s): ``(tau - offset) / (1 + drift)``."""
        return (np.asarray(tau, dtype=np.float64) - self.offset) / (1.0 + self.drift)


def align(measurement, run, kinematics, *, offset=None, search=1.0, drift=None, window=None, min_samples=None, knot_spacing=0.5) -> TcpAlignment:
    """Estimate a TCP measurement's clock against a run's and resample it at the run's rows.

    Parameters
    ----------
    measurement : pathlearn.TcpMeasurement
        Samples of the TCP (``time`` (M,) s in the sensor's clock, ``position`` (M, 3) m in the
        base frame, optionally ``orientation``) taken during ``run``. Not modified.
    run : pathlearn.Run
        The run measured, six joints; ``run.measured`` (the encoders, rad at ``k * run.dt``)
        is the reference on the controller's clock. ``run.true`` is not used. Not modified.
    kinematics : pathlearn.kinematics.Kinematics
        The robot's (``robot.kinematics``): the encoder TCP is ``kinematics.position``.
    offset : float, s, optional
        A guess of the sensor clock at controller time 0. Default None: the coarse search tries
        every lag at which the measurement and the run overlap (give a guess when the
        measurement covers several similar motions).
    search : float, s > 0, default 1
        With ``offset``, how far from it the coarse search looks (ignored without ``offset``).
    drift : float, optional
        The sensor clock rate minus 1 when it is known (from a calibration, or a synchronised
        clock: 0); only the offset is then fitted. Default None: estimated; a fitted drift beyond
        :data:`MAX_DRIFT` (2000 ppm, which no clock has: a run too short, or of one move, to tell a
        drift from an offset) is dropped and the offset fitted alone (drift 0).
    window : float, s > 0, optional
        Full width of the window of samples each row is estimated from (centred on the row);
        default ``run.dt``.
    min_samples : int >= 2, optional
        Fewest samples in a row's window (with at least one on each side of the row) for the row
        to be valid; default three quarters of the samples a full window holds at the
        measurement's median rate, at least 2.
    knot_spacing : float, s > 0, default 0.5
        Knot spacing of the smooth offset ``S(t)`` (the slowly varying gear deflection) of the fine
        fit. Much shorter, and it starts to explain the starts and stops of motion that tell a
        clock offset from a lag; much longer, and it cannot follow the deflection.

    Returns
    -------
    TcpAlignment

    Raises
    ------
    TypeError
        ``measurement``, ``run`` or ``kinematics`` of the wrong type.
    ShapeError
        ``run`` without six joints or with fewer than 4 rows.
    ValueError
        Fewer than :data:`MIN_FIT_SAMPLES` samples (in the measurement, or inside the run once
        aligned); the encoder TCP or the measured one never moves; the measurement does not
        overlap the run (with ``offset``: within ``search`` of it); its motion does not match the
        run's (the best speed correlation is below :data:`MIN_CORRELATION`); no row has enough
        samples; the sensed TCP's range of motion differs from the encoders' by more than
        :data:`MAX_SPAN_RATIO` or it lies farther than :data:`MAX_TCP_DISTANCE` from the encoders'
        (another run, frame or unit); an argument out of range (naming it).

    Notes
    -----
    Accuracy on the simulated Manutec r3 (``benchmarks/bench_tracker.py``): a 1 kHz tracker with
    15 um noise, its clock 0.3 s off and 200 ppm fast, 5 ms latency, 1 % dropouts, five tracker
    seeds. "Clock": the aligned controller time of each valid row's true sensor time minus the
    row's time; "TCP": ``position - FK(run.true)`` over the valid rows (the noise alone, averaged
    over a row's ~8 samples, is 15 / sqrt(8) = 5.3 um)::

        path (Table 2), speed                 clock rms   max     drift error    TCP rms
        hor. circle, downside, 375 mm/s        17 us      38 us    +9 +- 3 ppm    6.5 um  (Table 1)
        hor. circle, downside, 188 mm/s        71 us     155 us   +19 +- 3 ppm    9.3 um
        vert. circle, downside, 375 mm/s       27 us      69 us   +17 +- 4 ppm    7.3 um
        hor. + vert. circles, upside, 500      278 us     534 us  -121 +- 4 ppm   58 um    (training)
        hor. + vert. circles, upside, 250       67 us     132 us   -17 +- 2 ppm   12 um
        hor. circles along x, upside, 375       42 us      90 us   +12 +- 1 ppm   11 um
        hor. rectangles along x, upside, 375    70 us     140 us   +16 +- 1 ppm   16 um

    With the drift known (``drift=``) the clock is 6-26 us rms off on all but the 500 mm/s
    circles (218 us). The alignment cannot tell a clock offset from whatever the model ``S(t) + K
    a(t)`` leaves of the deflection where the speed changes: the error is set by that, not by the
    noise (a noise-free tracker does no better: 17 against 20 us rms on Table 1's circle, 278
    against 275 us on the 500 mm/s circles, one seed without dropouts), and it is largest where
    the true TCP moves against the encoders by most (the 500 mm/s circles: 30 um rms left
    unexplained, from the gears' dynamics; and the spline's knots, 0.5 s apart, follow the
    deflection's variation at that path's 1.9 s period only roughly). A true lag of the tool
    behind the encoders, the same while cruising as at the starts and stops, would be taken for
    part of the offset.

    The coarse search ignores the drift (it smears the speed profiles by ``|drift|`` times the
    run's duration); the fine fit starts from it and corrects the rest: on repeated moves of 60-300
    s at 200 ppm and 120 s at 500 ppm (60 ms gained over the run) the clock came within 6 us
    (``tests/sensing/test_align.py::test_a_long_run_with_a_large_drift``: 120 s, 500 ppm).
    """
    from ..kinematics import Kinematics

    if not isinstance(measurement, TcpMeasurement):
        raise TypeError(f"measurement: expected a pathlearn.TcpMeasurement, got {type(measurement).__name__}")
    if not isinstance(run, Run):
        raise TypeError(f"run: expected a pathlearn.Run, got {type(run).__name__}")
    if not isinstance(kinematics, Kinematics):
        raise TypeError(f"kinematics: expected a pathlearn.kinematics.Kinematics (e.g. robot.kinematics), got {type(kinematics).__name__}")
    if run.n_joints != 6:
        raise ShapeError(f"run: expected 6 joints like the kinematics, got {run.n_joints}")
    if run.n_samples < 4:
        raise ShapeError(f"run: expected at least 4 rows, got {run.n_samples}")
    search = as_positive("search", search)
    knot_spacing = as_positive("knot_spacing", knot_spacing)
    window = run.dt if window is None else as_positive("window", window)
    guess = None if offset is None else as_real("offset", offset, unit="(s)")
    known_drift = None if drift is None else as_real("drift", drift, unit="(clock rate minus 1)")
    if known_drift is not None and known_drift <= -1.0:
        raise ValueError(f"drift: expected a clock rate minus 1 greater than -1, got {drift!r}")
    if measurement.n_samples < MIN_FIT_SAMPLES:
        raise ValueError(f"measurement: {measurement.n_samples} samples, expected at least {MIN_FIT_SAMPLES} to estimate the time alignment")
    rows = run.time
    end = float(rows[-1])

    tau0 = float(measurement.time[0])
    tau = measurement.time - tau0  # relative sensor times: a large offset costs no precision
    p = measurement.position
    period = float(np.median(np.diff(tau)))
    if min_samples is None:
        min_samples = max(2, int(np.ceil(0.75 * window / period)))
    else:
        min_samples = as_count("min_samples", min_samples, minimum=2)

    encoder = kinematics.position(np.asarray(run.measured))
    sensed_range, encoder_range = float(np.ptp(p, axis=0).max()), float(np.ptp(encoder, axis=0).max())
    moving = min(sensed_range, encoder_range) > MIN_SPAN  # (a TCP that does not move is told below)
    if moving and not 1.0 / MAX_SPAN_RATIO <= sensed_range / encoder_range <= MAX_SPAN_RATIO:
        raise ValueError(
            f"measurement: the sensed TCP moves over {sensed_range:.4g} m, the encoders' TCP over {encoder_range:.4g} m: another unit "
            "(mm read as m?) or not a measurement of this run; the sensor's positions must be in m"
        )
    reference = CubicSpline(rows, encoder, axis=0)
    span = 2 * (int(round(ACCELERATION_SMOOTHING / run.dt)) // 2) + 1
    smooth = savgol_filter(encoder, span, 3, axis=0, mode="interp") if run.n_samples > span else encoder
    acceleration = CubicSpline(rows, smooth, axis=0).derivative(2)

    lag = _coarse_offset(tau, p, reference, end, period, None if guess is None else (guess - tau0, search), tau0)
    basis = _time_basis(end, knot_spacing)
    mid = 0.5 * float(tau[-1])
    alpha, beta = _fine_fit(tau - mid, p, reference, acceleration, basis, end, mid - lag, known_drift)
    if known_drift is None and abs(1.0 / beta - 1.0) > MAX_DRIFT:
        # a drift no clock has: the run (short, or one move) does not tell drift from offset; the offset alone
        alpha, beta = _fine_fit(tau - mid, p, reference, acceleration, basis, end, mid - lag, 0.0)

    t = alpha + beta * (tau - mid)  # controller time of every sample
    inside = (t >= 0.0) & (t <= end)
    coefficients = _Projector(_design(basis, acceleration, t[inside])).solve(p[inside] - reference(t[inside]))
    model = reference(t) + _design(basis, acceleration, np.clip(t, 0.0, end)) @ coefficients
    at_rows = reference(rows) + _design(basis, acceleration, rows) @ coefficients
    fit, valid, squares, dof = _local_fit(t, p - model, rows, window, min_samples)
    if not valid.any():
        raise ValueError(f"measurement: no row of the run has {min_samples} samples within its window of {window:g} s (min_samples, window)")
    position = np.where(valid[:, None], at_rows + fit, np.nan)
    distance = float(np.median(np.linalg.norm(position[valid] - encoder[valid], axis=1)))
    if distance > MAX_TCP_DISTANCE:
        raise ValueError(
            f"measurement: the sensed TCP is {distance:.4g} m from the encoders' TCP (the median over the rows; more than "
            f"{MAX_TCP_DISTANCE:g} m): it is in another frame or unit (mm read as m?), or not a measurement of this run; "
            "the sensor's positions must be in the robot's base frame, in m"
        )
    orientation = None
    if measurement.orientation is not None:
        quat = _local_fit(t, continuous_quaternions(measurement.orientation), rows, window, min_samples)[0]
        orientation = quat / np.linalg.norm(quat, axis=1, keepdims=True)
    return TcpAlignment(
        position=position,
        valid=valid,
        offset=tau0 + mid - alpha / beta,
        drift=1.0 / beta - 1.0,
        residual_std=float(np.sqrt(squares / (3 * dof))) if dof > 0 else float("nan"),
        orientation=orientation,
    )


def _fine_fit(tau, p, reference, acceleration, basis, end, alpha, known_drift):
    """Gauss-Newton with variable projection for the controller time ``t = alpha + beta tau`` of
    the sensor times ``tau`` (s, centred), from ``alpha`` (s) and ``beta = 1`` (or the known
    ``1 / (1 + drift)``). Returns ``(alpha, beta)``."""
    beta = 1.0 if known_drift is None else 1.0 / (1.0 + known_drift)
    velocity = reference.derivative(1)
    needed = max(MIN_FIT_SAMPLES, 2 * (basis.c.shape[1] + 3))
    for _ in range(MAX_ITERATIONS):
        t = alpha + beta * tau
        inside = (t >= 0.0) & (t <= end)
        n_inside = int(inside.sum())
        if n_inside < needed:
            raise ValueError(
                f"measurement: {n_inside} samples fall inside the run (controller times 0 to {end:g} s), expected at least {needed} to estimate the time alignment"
            )
        ti, taui = t[inside], tau[inside]
        projector = _Projector(_design(basis, acceleration, ti))
        v = velocity(ti)
        residual = projector.project(p[inside] - reference(ti))
        columns = [projector.project(-v).ravel()]
        if known_drift is None:
            columns.append(projector.project(-v * taui[:, None]).ravel())
        step = np.linalg.lstsq(np.column_stack(columns), -residual.ravel(), rcond=None)[0]
        alpha += step[0]
        moved = abs(step[0])
        if known_drift is None:
            beta += step[1]
            moved += abs(step[1]) * np.abs(taui).max()
        if moved < TIME_TOLERANCE:
            break
    return float(alpha), float(beta)


def _speed(position: np.ndarray, seen: np.ndarray, h: float) -> np.ndarray:
    """TCP speed (m/s) on a grid of step ``h`` (s) from positions (n, 3) m there, by central
    differences over :data:`SPEED_SPAN`; 0 where either end is not ``seen``."""
    m = max(1, int(round(SPEED_SPAN / (2 * h))))
    speed = np.zeros(position.shape[0])
    if position.shape[0] > 2 * m:
        diff = np.linalg.norm(position[2 * m :] - position[: -2 * m], axis=1) / (2 * m * h)
        speed[m:-m] = np.where(seen[2 * m :] & seen[: -2 * m], diff, 0.0)
    return speed


def _noise_level(tau: np.ndarray, p: np.ndarray, h: float) -> float:
    """m, a robust estimate of the position noise per axis from the second differences of
    positions (n, 3) over evenly spaced consecutive samples (spacing ``h``, s)."""
    steps = np.diff(tau)
    even = (np.abs(steps[1:] - h) < 0.1 * h) & (np.abs(steps[:-1] - h) < 0.1 * h)
    second = (p[2:] - 2 * p[1:-1] + p[:-2])[even]
    if second.size == 0:
        return 0.0
    return float(1.4826 * np.median(np.abs(second)) / np.sqrt(6.0))  # white noise: var = 6 sigma²


def _coarse_offset(tau: np.ndarray, p: np.ndarray, reference: CubicSpline, end: float, h: float, prior: tuple[float, float] | None, tau0: float) -> float:
    """Sensor time (relative to its first sample ``tau0``, s) at controller time 0 that best lines
    up the sensor's and the encoders' TCP speeds, to a fraction of the sensor period ``h`` (s).
    ``prior``: a guess of it (relative, s) and how far from it to look (s)."""
    n_grid = int(np.floor(tau[-1] / h)) + 1
    grid = np.arange(n_grid) * h
    k = np.clip(np.searchsorted(tau, grid), 1, tau.size - 1)
    nearest = np.minimum(np.abs(tau[k] - grid), np.abs(tau[k - 1] - grid))
    seen = nearest <= 1.5 * h
    sensor = _speed(np.column_stack([np.interp(grid, tau, p[:, i]) for i in range(3)]), seen, h)
    m = max(1, int(round(SPEED_SPAN / (2 * h))))
    floor = 4.0 * np.sqrt(2.0) * _noise_level(tau, p, h) / (2 * m * h)  # what the noise alone makes of the speed
    sensor = np.maximum(sensor - floor, 0.0)
    n_enc = int(np.floor(end / h)) + 1
    encoder = _speed(reference(np.arange(n_enc) * h), np.ones(n_enc, dtype=bool), h)
    if encoder.max() < MIN_SPEED:
        raise ValueError(f"run: the encoder TCP does not move (at most {encoder.max():.3g} m/s): a time alignment needs motion")
    if sensor.max() < MIN_SPEED:
        raise ValueError(
            f"measurement: the TCP it saw does not move (at most {sensor.max():.3g} m/s above its noise of {floor:.3g} m/s): a time alignment needs motion"
        )
    score = fftconvolve(sensor, encoder[::-1]) / np.sqrt(np.sum(sensor**2) * np.sum(encoder**2))
    lags = (np.arange(score.size) - (n_enc - 1)) * h  # the sensor time at controller time 0 of each lag
    allowed = (lags + end >= 0.0) & (lags <= tau[-1])  # the run and the measurement overlap
    if prior is not None:
        centre, search = prior
        allowed &= np.abs(lags - centre) <= search
        if not allowed.any():
            raise ValueError(
                f"measurement: does not overlap the run with the offset given (offset {tau0 + centre:.6g} s, search {search:g} s): the run would "
                f"cover sensor times {tau0 + centre - search:.6g} to {tau0 + centre + search + end:.6g} s, the measurement spans {tau0:.6g} to {tau0 + tau[-1]:.6g} s"
            )
    score = np.where(allowed, score, -np.inf)
    best = int(np.argmax(score))
    if not score[best] >= MIN_CORRELATION:
        raise ValueError(
            f"measurement: its motion does not match the run's (best correlation of the TCP speeds {max(score[best], 0.0):.3g} at any overlap, "
            f"expected at least {MIN_CORRELATION}): is it a measurement of this run?"
        )
    shift = 0.0
    if 0 < best < score.size - 1 and np.isfinite(score[best - 1]) and np.isfinite(score[best + 1]):
        a, b, c = score[best - 1], score[best], score[best + 1]
        if a - 2 * b + c < 0:
            shift = 0.5 * (a - c) / (a - 2 * b + c)
    return float(lags[best] + shift * h)


def _time_basis(end: float, spacing: float) -> BSpline:
    """Cubic B-spline basis on [0, end] s with knots about ``spacing`` s apart (at least one interval)."""
    n = max(1, int(round(end / spacing)))
    inner = np.linspace(0.0, end, n + 1)
    knots = np.concatenate([[0.0] * 3, inner, [end] * 3])
    return BSpline(knots, np.eye(n + 3), 3, extrapolate=False)


def _design(basis: BSpline, acceleration, t: np.ndarray) -> sparse.csr_matrix:
    """Sparse design (n, n_basis + 3): the spline basis at ``t`` and the acceleration (m/s²)."""
    B = BSpline.design_matrix(np.clip(t, basis.t[0], basis.t[-1]), basis.t, basis.k)
    return sparse.hstack([B, sparse.csr_matrix(acceleration(t))], format="csr")


class _Projector:
    """Least squares on a sparse design ``D`` by its (ridged) normal equations: ``solve(y)`` the
    coefficients, ``project(y)`` the residual ``y - D solve(y)``, for (n, m) right-hand sides."""

    def __init__(self, design: sparse.csr_matrix):
        scale = np.sqrt(np.asarray(design.multiply(design).sum(axis=0)).ravel())
        scale[scale == 0] = 1.0
        self._scale = 1.0 / scale
        self._design = design @ sparse.diags(self._scale)
        normal = (self._design.T @ self._design).tocsc()
        self._lu = splu(normal + 1e-10 * sparse.identity(normal.shape[0], format="csc"))

    def solve(self, y: np.ndarray) -> np.ndarray:
        return self._lu.solve(np.asarray(self._design.T @ y)) * self._scale[:, None]

    def project(self, y: np.ndarray) -> np.ndarray:
        return y - self._design @ self._lu.solve(np.asarray(self._design.T @ y))


def _local_fit(t: np.ndarray, y: np.ndarray, rows: np.ndarray, window: float, min_samples: int):
    """Straight-line least-squares fits of ``y`` (n, m) at sample times ``t`` (n,) s within
    ``window`` s around each of ``rows`` (N,) s. Returns the fits' values at the rows (N, m), the
    valid rows (N,) (at least ``min_samples`` samples, on both sides), and the sum of squared
    residuals and the degrees of freedom over the valid rows."""
    lo = np.searchsorted(t, rows - 0.5 * window, side="left")
    hi = np.searchsorted(t, rows + 0.5 * window, side="right")
    count = hi - lo
    width = max(int(count.max()), 1)
    index = lo[:, None] + np.arange(width)
    mask = np.arange(width) < count[:, None]
    index = np.where(mask, index, 0)
    u = np.where(mask, t[index] - rows[:, None], 0.0)
    w = mask.astype(np.float64)
    s0, s1, s2 = w.sum(axis=1), (w * u).sum(axis=1), (w * u * u).sum(axis=1)
    umin = np.where(mask, u, np.inf).min(axis=1)
    umax = np.where(mask, u, -np.inf).max(axis=1)
    det = s0 * s2 - s1 * s1
    valid = (count >= min_samples) & (umin <= 0.0) & (umax >= 0.0) & (det > 1e-30)
    yw = np.where(mask[:, :, None], y[index], 0.0)
    sy = yw.sum(axis=1)
    suy = (u[:, :, None] * yw).sum(axis=1)
    safe = np.where(valid, det, 1.0)[:, None]
    intercept = (s2[:, None] * sy - s1[:, None] * suy) / safe
    slope = (s0[:, None] * suy - s1[:, None] * sy) / safe
    fitted = intercept[:, None, :] + slope[:, None, :] * u[:, :, None]
    squares = np.where(mask[:, :, None] & valid[:, None, None], (yw - fitted) ** 2, 0.0).sum()
    dof = int(np.sum(np.where(valid, count - 2, 0)))
    return np.where(valid[:, None], intercept, np.nan), valid, float(squares), dof
