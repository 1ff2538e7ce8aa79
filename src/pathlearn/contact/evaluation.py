r"""Section 4.2: the radial path error along a known contour from the compliant sensor (Table 3).

Along the contour the encoders give the TCP's measured radial position ``rho_meas``; the sensor
gives the deviation ``delta`` of the contact point from the TCP (:meth:`CompliantSensor.deviation`
of the reading without the gripper's weight and inertia). Treating the sensor as stiff against
the path errors to be verified, the contact point, on the contour, lies at

.. math:: p_c = p_{meas} + \delta, \qquad c(\theta_c) = |p_c|_\rho

("the sensed contour": its radius ``c`` at the contact point's angle ``theta_c``), about
``rho_meas + delta_rho`` with ``delta_rho`` the radial part of ``delta``. Friction needs no
further compensation: it acts, and deflects the tip, along the contour, which moves the contact
point along the contour and not off it. All quantities are resampled on one grid of contour
angles (periodic linear interpolation: the measured TCP's angle for the encoder errors, the
contact point's for the contour), so that tests at different speeds compare point by point;
means are over the grid, i.e. along the contour.

Per test i, with ``R_path`` the planned radius:

- measured path error: ``mean |rho_meas,i - R_path|`` (what the encoders show);
- difference between sensed contour and contour of the 1st test: ``mean |c_i - c_1|``. The
  contour does not move, so ``c_i - c_1`` is the change of the part of the radial error the
  encoders do not see (joint elasticity under dynamic forces, repeatability);
- total (sensed) path error: ``mean |rho_meas,i - R_path - (c_i - c_1)|``: the TCP put at the
  contour of the 1st test displaced by the deviation sensed in test i. The absolute position of
  the contour is unknown, so this is relative to test 1 (whose static error cannot be seen);
- true path error: ``mean |rho_true,i - R_path|`` from the simulator's true link angles (in the
  angle of the true TCP), when the run has them.

Figure 7 of the paper plots ``|c_i - rho_meas,i|`` (about ``|delta_rho,i|``) along the contour: positive
(the preload), modulated by the contour's irregularities, alike for all tests.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.signal import butter, filtfilt

from .._validation import as_count, as_positive, readonly
from ..interfaces import Run
from .forces import ACCELERATION_WINDOW, _flange, sensed_contact_wrench
from .model import ContourContact

#: Default cut-off (Hz) of the zero-phase low-pass applied to the sensed deviation.
SENSOR_CUTOFF = 10.0


def sensed_deviation(run: Run, kinematics, contact: ContourContact, *, window: float = ACCELERATION_WINDOW, cutoff: float | None = SENSOR_CUTOFF) -> np.ndarray:
    """Deviation (N, 3) m of the contact point from the measured TCP, from the sensor reading.

    ``CompliantSensor.deviation`` of :func:`~pathlearn.contact.forces.sensed_contact_wrench`
    (the gripper's weight and inertia removed), lever from the flange to the TCP at the
    measured joint angles, then low-passed without phase shift (Butterworth, 2nd order run
    forwards and backwards) at ``cutoff`` Hz (``None``: unfiltered). The filter removes what the
    compensation cannot: the gripper's inertia under the arm's gear vibrations (15-25 Hz on
    the simulated robot), which the encoders do not see; 10 Hz keeps the contour's shape up to
    order 8 at 375 mm/s (4 Hz, 1 % lower).
    """
    wrench = sensed_contact_wrench(run, kinematics, contact, window=window)
    origin, _ = _flange(kinematics, run.measured)
    lever = kinematics.position(run.measured) - origin
    delta = contact.sensor.deviation(wrench[:, :3], wrench[:, 3:], lever)
    if cutoff is None:
        return delta
    cutoff = as_positive("cutoff", cutoff)
    nyquist = 0.5 / run.dt
    if cutoff >= nyquist:
        raise ValueError(f"cutoff: expected a frequency below the Nyquist frequency {nyquist:g} Hz, got {cutoff:g} Hz")
    b, a = butter(2, cutoff, fs=1.0 / run.dt)
    if delta.shape[0] <= 3 * max(len(a), len(b)):
        raise ValueError(f"run: expected more than {3 * max(len(a), len(b))} samples to filter the sensed deviation, got {delta.shape[0]}")
    return filtfilt(b, a, delta, axis=0)


def _on_grid(theta, values, grid, name):
    """Periodic interpolation of ``values`` sampled at angles ``theta`` onto ``grid`` (rad)."""
    t = np.mod(theta, 2 * np.pi)
    order = np.argsort(t, kind="stable")
    t = t[order]
    gaps = np.diff(np.concatenate([t, [t[0] + 2 * np.pi]]))
    step = 2 * np.pi / grid.size
    if gaps.max() > max(5 * step, np.radians(5.0)):
        k = int(np.argmax(gaps))
        raise ValueError(
            f"{name}: expected a run around the whole contour, but no sample lies between {np.degrees(t[k]):.1f} and {np.degrees(t[k] + gaps[k]):.1f} deg"
        )
    return np.interp(grid, t, values[order], period=2 * np.pi)


@dataclass(frozen=True)
class TrackingTest:
    """One contour-tracking run evaluated along the contour (arrays on :attr:`TrackingEvaluation.angle`).

    Attributes
    ----------
    measured_mm : float, mean |measured radial error| (encoders)
    contour_difference_mm : float or None, mean |sensed contour - that of test 1|; None for test 1
    sensed_total_mm : float, mean |total sensed radial error|; for test 1, the reference, it
        equals its measured error by construction
    true_mm : float or None, mean |true radial error|; None without ``run.true``
    measured : (M,) m, ``rho_meas - R_path``
    deviation : (M,) m, sensed minus measured radial position, ``c - rho_meas`` (about the
        sensed radial deviation ``delta_rho``; Figure 7 plots its absolute value)
    contour : (M,) m, sensed contour ``c`` minus the nominal contour radius
    sensed : (M,) m, total sensed radial error ``rho_meas - R_path - (c - c_1)``
    true : (M,) m or None, ``rho_true - R_path``
    """

    measured_mm: float
    contour_difference_mm: float | None
    sensed_total_mm: float
    true_mm: float | None
    measured: np.ndarray
    deviation: np.ndarray
    contour: np.ndarray
    sensed: np.ndarray | None
    true: np.ndarray | None

    def __post_init__(self):
        for name in ("measured", "deviation", "contour", "sensed", "true"):
            value = getattr(self, name)
            if value is not None:
                object.__setattr__(self, name, readonly(value))


@dataclass(frozen=True)
class TrackingEvaluation:
    """Table 3 and Figure 7 of the paper for a series of contour-tracking runs.

    Attributes
    ----------
    angle : (M,) rad, contour angles of the per-angle arrays (from world x towards world y)
    tests : tuple of TrackingTest, in the order of the runs (test 1 is the reference)
    path_radius : float m, the planned radius the errors are measured against
    """

    angle: np.ndarray
    tests: tuple[TrackingTest, ...]
    path_radius: float

    def __post_init__(self):
        object.__setattr__(self, "angle", readonly(self.angle))

    def table(self) -> list[dict]:
        """One row per test: ``test`` (1-based), ``measured_mm``, ``contour_difference_mm``, ``sensed_total_mm``, ``true_mm``."""
        return [
            {
                "test": i + 1,
                "measured_mm": t.measured_mm,
                "contour_difference_mm": t.contour_difference_mm,
                "sensed_total_mm": t.sensed_total_mm,
                "true_mm": t.true_mm,
            }
            for i, t in enumerate(self.tests)
        ]

    @property
    def figure7_mm(self) -> np.ndarray:
        """(n_tests, M) mm, ``|sensed - measured radial position|`` along the contour (paper, Figure 7)."""
        return np.abs(np.stack([t.deviation for t in self.tests])) * 1e3


def evaluate_tracking(
    runs,
    kinematics,
    contact: ContourContact,
    *,
    n_angles: int = 720,
    window: float = ACCELERATION_WINDOW,
    cutoff: float | None = SENSOR_CUTOFF,
) -> TrackingEvaluation:
    """Evaluate contour-tracking runs as in the paper's section 4.2 and Table 3.

    Parameters
    ----------
    runs : sequence of Run
        Each once around ``contact``'s contour along its :func:`tracking_path` (any speed), with
        ``run.wrench``; the first is the reference test (the paper's test 1: 31 mm/s with the
        learned feedforward).
    kinematics : Kinematics, the robot's (its tool offset is the TCP and the sensor's lever)
    contact : ContourContact, the set-up the runs were made with
    n_angles : int, size of the grid of contour angles (default 720: every 0.5 deg)
    window : float s, span of the fit estimating the gripper's acceleration
    cutoff : float Hz or None, low-pass of the sensed deviation (:func:`sensed_deviation`)

    Returns
    -------
    TrackingEvaluation
        ``.table()`` gives the four Table-3 numbers per test (mm), ``.figure7_mm`` Figure 7.

    Raises
    ------
    ValueError
        No runs, a run without sensor data, or a run that does not cover the whole contour.
    """
    runs = list(runs)
    if not runs:
        raise ValueError("runs: expected at least one Run, got none")
    n_angles = as_count("n_angles", n_angles, minimum=8)
    grid = np.arange(n_angles) * (2 * np.pi / n_angles)
    contour = contact.contour
    radius = contact.path_radius
    rows = []
    for i, run in enumerate(runs):
        if not isinstance(run, Run):
            raise TypeError(f"runs[{i}]: expected a pathlearn.Run, got {type(run).__name__}")
        if run.wrench is None:
            raise ValueError(f"runs[{i}]: expected a run with a force/torque sensor reading (run.wrench), got wrench=None")
        p = kinematics.position(run.measured)
        tip = p + sensed_deviation(run, kinematics, contact, window=window, cutoff=cutoff)
        measured = _on_grid(contour.angle(p), contour.radial_distance(p) - radius, grid, f"runs[{i}]")
        sensed_contour = _on_grid(contour.angle(tip), contour.radial_distance(tip) - contour.radius, grid, f"runs[{i}]")
        deviation = sensed_contour + contour.radius - radius - measured
        true = None
        if run.true is not None:
            pt = kinematics.position(run.true)
            true = _on_grid(contour.angle(pt), contour.radial_distance(pt) - radius, grid, f"runs[{i}]")
        rows.append((measured, deviation, sensed_contour, true))
    reference = rows[0][2]
    tests = []
    for i, (measured, deviation, sensed_contour, true) in enumerate(rows):
        change = sensed_contour - reference
        difference = None if i == 0 else float(np.mean(np.abs(change)) * 1e3)
        sensed = measured - change
        tests.append(
            TrackingTest(
                measured_mm=float(np.mean(np.abs(measured)) * 1e3),
                contour_difference_mm=difference,
                sensed_total_mm=float(np.mean(np.abs(sensed)) * 1e3),
                true_mm=None if true is None else float(np.mean(np.abs(true)) * 1e3),
                measured=measured,
                deviation=deviation,
                contour=sensed_contour,
                sensed=sensed,
                true=true,
            )
        )
    return TrackingEvaluation(angle=grid, tests=tuple(tests), path_radius=radius)
