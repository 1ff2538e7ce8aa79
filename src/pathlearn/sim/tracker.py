"""A simulated laser tracker: the true tool centre point on the tracker's own clock.

:class:`LaserTracker` is a :class:`pathlearn.TcpSensor`. It reads a simulated run's true
link-side motion (``run.true``) and reports what a laser tracker would have logged: positions in
the robot's base frame (and optionally orientations, as a 6-DOF probe), sampled regularly on its
own clock, which is offset from and runs at a slightly different rate than the controller's,
started late by the latency of the start signal, noisy, and with rows missing where the line of
sight broke. :func:`pathlearn.sensing.align` estimates the clock and brings it back to the rows.
"""

from __future__ import annotations

import numpy as np
from scipy.interpolate import CubicSpline
from scipy.spatial.transform import Rotation

from .._validation import as_positive, as_real, as_seed, as_vector, check_samples, readonly
from ..errors import ShapeError
from ..interfaces import Run, TcpMeasurement
from ..interfaces.tcp import continuous_quaternions

__all__ = ["LaserTracker"]

#: m, default position of the tracker head in the robot's base frame: 2.5 m in front of the
#: base, 0.5 m up (on a tripod, looking at the workspace of the Manutec r3).
DEFAULT_STATION = (2.5, 0.0, 0.5)


class LaserTracker:
    """A laser tracker (or 6-DOF probe) measuring the true TCP of a simulated run.

    Parameters
    ----------
    kinematics : pathlearn.kinematics.Kinematics
        Maps the run's true joint angles to the TCP (use the robot's, ``robot.kinematics``).
    rate : float, Hz, default 1000
        Samples per second of the tracker's own clock: it samples at ``tau = j / rate`` for every
        integer ``j`` (a free-running clock; the phase of its samples against the controller's
        rows follows from the clock offset).
    latency : float, s >= 0, default 0.002
        How late the controller's start and stop signal reaches the tracker. The tracker starts
        logging at controller time ``latency`` and would stop at ``T + latency``, ``T = (N - 1) *
        run.dt`` the run's last row; the run records nothing after ``T``, so the log covers the
        controller times ``[latency, T]``. Every sample is stamped with the true time of its
        measurement in the tracker's clock (latency delays delivery, not the stamps).
    noise_std : float, m >= 0, default 15e-6
        Standard deviation of the Gaussian position noise on each axis (x, y, z), independent
        from sample to sample (a laser tracker's order: 15 um).
    seed : int >= 0, default 0
        Seeds the generator of the noise and the dropouts, created here: two trackers built alike
        measure the same runs alike; successive :meth:`measure` calls of one tracker draw fresh
        noise.
    clock_offset : float, s, default 0
        The tracker's clock at controller time 0.
    clock_drift : float, dimensionless, > -1, default 0
        The tracker's clock rate minus 1 (200e-6: 200 ppm fast). Tracker time ``tau`` and
        controller time ``t`` (row ``k`` at ``t = k * run.dt``) are related by
        ``tau = clock_offset + (1 + clock_drift) * t``.
    noise_per_metre : float, m/m >= 0, default 0
        A distance-dependent part of the noise, as trackers are specified (``A + B L``): the
        standard deviation per axis is ``noise_std + noise_per_metre * L`` with ``L`` (m) the
        distance of the TCP from ``station``.
    station : (3,) m, default (2.5, 0, 0.5)
        Where the tracker head stands in the base frame (used only by ``noise_per_metre``).
    dropout : float in [0, 1), default 0
        Expected fraction of samples lost to breaks of the line of sight. Lost samples are absent
        from the measurement (its times have gaps), never NaN.
    dropout_burst : float, s > 0, default 0.02
        Mean duration of one break: samples are lost in bursts, a two-state Markov chain over
        the samples (lost -> seen with probability ``1 / (dropout_burst * rate)`` per sample, seen
        -> lost such that ``dropout`` of the samples are lost on average), starting in its
        stationary state.
    orientation : bool, default False
        Also measure the TCP's orientation (a 6-DOF probe): ``TcpMeasurement.orientation`` holds
        unit quaternions ``w, x, y, z`` of the tool axes in the base frame, continuous in sign
        along the measurement (the first with ``w >= 0``). False: ``orientation`` is None.
    orientation_noise_std : float, rad >= 0, default 1e-4
        Standard deviation of the orientation noise: each sample is turned by a rotation vector
        (base frame) whose three components are independent Gaussians of this deviation.

    Notes
    -----
    The true TCP between the run's rows. ``run.true`` holds the link angles at the rows ``k *
    run.dt`` only; the tracker interpolates them with a cubic spline in joint space
    (:class:`scipy.interpolate.CubicSpline`, not-a-knot ends) and applies the forward
    kinematics. Checked against the simulator's own motion between the rows (the 8 ms run
    simulated again at a 1 ms command period with the commands interpolated exactly as its
    fine interpolation does, which reproduces its rows bit for bit): on Table 1's circle at
    375 mm/s the interpolated TCP is 0.11 um rms and 1.1 um at most from the simulated one
    (``tests/sim/test_tracker.py``); linear interpolation in joint space would be 4 um rms,
    14 um at most.

    What is drawn from the generator, in this order, for every sample of the clock's span
    (before the dropouts are taken out): the position noise (3 values), the orientation noise (3,
    with ``orientation``), then the dropouts. The noise of a sample therefore does not depend on
    ``dropout``.
    """

    def __init__(
        self,
        kinematics,
        rate=1000.0,
        latency=0.002,
        noise_std=15e-6,
        seed=0,
        *,
        clock_offset=0.0,
        clock_drift=0.0,
        noise_per_metre=0.0,
        station=DEFAULT_STATION,
        dropout=0.0,
        dropout_burst=0.02,
        orientation=False,
        orientation_noise_std=1e-4,
    ):
        from ..kinematics import Kinematics

        if not isinstance(kinematics, Kinematics):
            raise TypeError(f"kinematics: expected a pathlearn.kinematics.Kinematics (e.g. robot.kinematics), got {type(kinematics).__name__}")
        self.kinematics = kinematics
        self.rate = as_positive("rate", rate)
        self.latency = as_positive("latency", latency, allow_zero=True)
        self.noise_std = as_positive("noise_std", noise_std, allow_zero=True)
        self.seed = as_seed("seed", seed)
        self.clock_offset = as_real("clock_offset", clock_offset, unit="(s)")
        self.clock_drift = as_real("clock_drift", clock_drift, unit="(dimensionless, 200e-6 = 200 ppm)")
        if self.clock_drift <= -1.0:
            raise ValueError(f"clock_drift: expected a clock rate minus 1 greater than -1 (a clock that runs forwards), got {clock_drift!r}")
        self.noise_per_metre = as_positive("noise_per_metre", noise_per_metre, allow_zero=True)
        self.station = readonly(as_vector("station", station, size=3, item="coordinate"))
        self.dropout = as_positive("dropout", dropout, allow_zero=True)
        if self.dropout >= 1.0:
            raise ValueError(f"dropout: expected a fraction of lost samples in [0, 1), got {dropout!r}")
        self.dropout_burst = as_positive("dropout_burst", dropout_burst)
        if not isinstance(orientation, (bool, np.bool_)):
            raise TypeError(f"orientation: expected True or False, got {orientation!r} ({type(orientation).__name__})")
        self.orientation = bool(orientation)
        self.orientation_noise_std = as_positive("orientation_noise_std", orientation_noise_std, allow_zero=True)
        self._rng = np.random.default_rng(self.seed)

    def __repr__(self) -> str:
        extra = ", orientation" if self.orientation else ""
        return (
            f"LaserTracker(rate={self.rate:g} Hz, latency={1e3 * self.latency:g} ms, noise_std={1e6 * self.noise_std:g} um, "
            f"clock_offset={self.clock_offset:g} s, clock_drift={1e6 * self.clock_drift:g} ppm, dropout={self.dropout:g}{extra})"
        )

    def controller_time(self, tau) -> np.ndarray:
        """Controller time (s) of tracker times ``tau`` (s): ``(tau - clock_offset) / (1 + clock_drift)``."""
        return (np.asarray(tau, dtype=np.float64) - self.clock_offset) / (1.0 + self.clock_drift)

    def tracker_time(self, t) -> np.ndarray:
        """Tracker time (s) of controller times ``t`` (s): ``clock_offset + (1 + clock_drift) t``."""
        return self.clock_offset + (1.0 + self.clock_drift) * np.asarray(t, dtype=np.float64)

    def measure(self, run: Run) -> TcpMeasurement:
        """What the tracker logs during ``run``: true TCP positions on the tracker's clock.

        Parameters
        ----------
        run : pathlearn.Run
            A simulated run with ``run.true`` (the link angles, rad, at the rows ``k * run.dt``),
            six joints. Not modified.

        Returns
        -------
        TcpMeasurement
            ``time`` (M,) s in the tracker's clock, ``position`` (M, 3) m in the base frame,
            ``orientation`` (M, 4) unit quaternions ``w, x, y, z`` or None; the samples at the
            tracker's ticks inside the controller times ``[latency, T]`` (see the class), less the
            dropouts.

        Raises
        ------
        TypeError
            ``run`` is not a :class:`pathlearn.Run`.
        ValueError
            ``run.true`` is None (a real robot's run: only a real tracker can measure it), the run
            is shorter than the latency, or fewer than 2 samples are left.
        ShapeError
            The run does not have six joints.
        """
        if not isinstance(run, Run):
            raise TypeError(f"run: expected a pathlearn.Run, got {type(run).__name__}")
        if run.true is None:
            raise ValueError(
                "run.true: is None (a real robot's run records no true link angles); the simulated tracker measures the true TCP of a "
                "simulated run: use a real tracker's log (a pathlearn.TcpMeasurement) for a real robot"
            )
        if run.n_joints != 6:
            raise ShapeError(f"run: expected 6 joints like the kinematics, got {run.n_joints}")
        if run.n_samples < 2:
            raise ShapeError(f"run: expected at least 2 rows to interpolate between, got {run.n_samples}")
        end = (run.n_samples - 1) * run.dt
        if self.latency >= end:
            raise ValueError(f"run: lasts {end:g} s (its last row), no longer than the tracker's latency {self.latency:g} s: the tracker logs nothing")
        first = int(np.ceil(self.tracker_time(self.latency) * self.rate - 1e-9))
        last = int(np.floor(self.tracker_time(end) * self.rate + 1e-9))
        n = check_samples("run", last - first + 1, what="tracker samples")
        tau = np.arange(first, last + 1, dtype=np.float64) / self.rate
        t = np.clip(self.controller_time(tau), 0.0, end)
        q = CubicSpline(np.arange(run.n_samples) * run.dt, np.asarray(run.true), axis=0)(t)
        position, rotation = self.kinematics.forward(q)
        std = self.noise_std + self.noise_per_metre * np.linalg.norm(position - self.station, axis=1)
        position = position + self._rng.standard_normal((n, 3)) * std[:, None]
        quaternion = None
        if self.orientation:
            turn = Rotation.from_rotvec(self._rng.standard_normal((n, 3)) * self.orientation_noise_std)
            quaternion = (turn * Rotation.from_matrix(rotation)).as_quat(scalar_first=True)
            quaternion = continuous_quaternions(quaternion if quaternion[0, 0] >= 0 else -quaternion)
        seen = ~dropouts(self._rng, n, self.dropout, self.dropout_burst * self.rate)
        if seen.sum() < 2:
            raise ValueError(f"dropout: {int(seen.sum())} of {n} samples left after the dropouts (dropout={self.dropout:g}), expected at least 2")
        return TcpMeasurement(time=tau[seen], position=position[seen], orientation=None if quaternion is None else quaternion[seen])


def dropouts(rng: np.random.Generator, n: int, fraction: float, burst: float) -> np.ndarray:
    """(n,) bool, True where a sample is lost: bursts of a two-state Markov chain over the samples.

    ``fraction`` in [0, 1) is the stationary share of lost samples, ``burst`` (samples, > 0) the
    mean length of a lost burst (at least one sample). Seen and lost stretches alternate with
    geometric lengths of means ``burst (1 - fraction) / fraction`` and ``burst``; the chain starts
    in its stationary state.
    """
    lost = np.zeros(n, dtype=bool)
    if fraction == 0.0 or n == 0:
        return lost
    p_end = 1.0 / max(burst, 1.0)  # lost -> seen, per sample
    p_start = min(fraction * p_end / (1.0 - fraction), 1.0)  # seen -> lost, per sample
    state = bool(rng.random() < fraction)
    k = 0
    while k < n:
        length = int(rng.geometric(p_end if state else p_start))
        if state:
            lost[k : k + length] = True
        k += length
        state = not state
    return lost
