"""The demo's experiments as typed results: what the tables, the report, the figures and the JSON read.

Errors are kept as :class:`pathlearn.metrics.PathErrors` (SI: rad and m) or, for the contact
evaluation, as :class:`pathlearn.contact.TrackingTest` (mm, as its names say). The ``table``
methods give the numbers in the paper's units and the JSON's layout (mrad and mm), so the printed
tables and the JSON read the same values.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..contact import ContourContact, TrackingEvaluation, TrackingTest
from ..feedforward import Feedforward
from ..identification import JointModels
from ..interfaces import Run
from ..kinematics import Kinematics
from ..learning import LearnResult
from ..metrics import PathErrors
from ..sensing import StaticDeflection
from .contact_setup import FIGURE7_TESTS

#: Table 1's columns, in the paper's order.
TABLE1_COLUMNS = ("without", "commands", "feedforward")


@dataclass(frozen=True, eq=False)
class RunErrors:
    """The errors of one execution against its desired path.

    Attributes
    ----------
    encoders : PathErrors, from the motor encoders (what the learning sees, as in the paper)
    true : PathErrors, from the simulator's link-side angles (what a laser tracker would see)
    """

    encoders: PathErrors
    true: PathErrors


@dataclass(frozen=True, eq=False)
class LearnedPath:
    """A path whose commands were learned.

    Attributes
    ----------
    name : str, the paper's name of the path (or ours, in contact)
    speed_mm_s : int, mm/s
    q_des : (N, 6) rad, the desired joint angles at the command period
    learned : LearnResult, every execution and its encoder errors (``history[i].cartesian``)
    """

    name: str
    speed_mm_s: int
    q_des: np.ndarray
    learned: LearnResult


@dataclass(frozen=True, eq=False)
class Table1Result:
    """Table 1: Table 1's circle without learning, with the learned commands, with the feedforward.

    Attributes
    ----------
    learning : LearnedPath, the circle and its learning
    without, commands, feedforward : RunErrors, the three columns
    static_deflection_m : float m, the gears' sag under gravity at rest at the start of the
        circle, which the motor encoders cannot see: a static part of every true error
    """

    learning: LearnedPath
    without: RunErrors
    commands: RunErrors
    feedforward: RunErrors
    static_deflection_m: float

    def table(self, *, true: bool = False) -> dict[str, dict[str, float]]:
        """Column -> the paper's nine criteria (mrad, mm), from the encoders or (``true``) the link side."""
        return {c: getattr(getattr(self, c), "true" if true else "encoders").table() for c in TABLE1_COLUMNS}


@dataclass(frozen=True)
class Diagnosis:
    """Where the encoder errors of one run lie (see :func:`pathlearn.reports.analysis.diagnose`).

    Attributes
    ----------
    joint : int, 0-based, the joint with the largest mean error
    joint_mean_rad : float rad, its mean error
    reversals : int, direction reversals of that joint along the desired path
    near_reversals_rad, elsewhere_rad : float rad or None, its mean error from 40 ms before to
        80 ms after a reversal (where friction changes sign) and elsewhere; None when either part is empty
    quarter_pose_m : tuple of 4 float m, mean pose error in each quarter of the run
    worst_quarter_tcp_m : tuple of 3 float m, mean desired TCP position in the worst quarter
    """

    joint: int
    joint_mean_rad: float
    reversals: int
    near_reversals_rad: float | None
    elsewhere_rad: float | None
    quarter_pose_m: tuple[float, ...]
    worst_quarter_tcp_m: tuple[float, ...]


@dataclass(frozen=True, eq=False)
class Table2Row:
    """One row of Table 2: a path at one speed without and with the feedforward.

    Attributes
    ----------
    path : str, the paper's name of the path
    speed_mm_s : int, mm/s
    q_des : (N, 6) rad, the desired joint angles
    without, feedforward : RunErrors
    diagnosis : Diagnosis of the feedforward run's encoder errors
    """

    path: str
    speed_mm_s: int
    q_des: np.ndarray
    without: RunErrors
    feedforward: RunErrors
    diagnosis: Diagnosis

    def table(self, *, true: bool = False) -> dict:
        """``path``, ``speed_mm_s`` and the mean Cartesian pose errors ``without_mm``, ``feedforward_mm``."""
        side = "true" if true else "encoders"
        return {
            "path": self.path,
            "speed_mm_s": self.speed_mm_s,
            "without_mm": getattr(self.without, side).pose_mean * 1e3,
            "feedforward_mm": getattr(self.feedforward, side).pose_mean * 1e3,
        }


@dataclass(frozen=True, eq=False)
class Table3Row:
    """One test of Table 3.

    Attributes
    ----------
    test : int, 1-7 (test 1 is the reference)
    speed_mm_s : int, mm/s
    controller : str, ``"feedforward"`` (eq. 5) or ``"original"`` (commands = desired joints)
    errors : TrackingTest, mean radial errors along the contour (mm) and their per-angle arrays
    run : Run, the execution
    """

    test: int
    speed_mm_s: int
    controller: str
    errors: TrackingTest
    run: Run

    def table(self) -> dict:
        """The row in the paper's layout: test, speed, controller and the four errors in mm."""
        e = self.errors
        return {
            "test": self.test,
            "speed_mm_s": self.speed_mm_s,
            "controller": self.controller,
            "measured_mm": e.measured_mm,
            "contour_difference_mm": e.contour_difference_mm,
            "sensed_total_mm": e.sensed_total_mm,
            "true_mm": e.true_mm,
        }


@dataclass(frozen=True, eq=False)
class ForceTerms:
    """Eq. (5) against eq. (4) trained on the same data, in paired runs (same noise) along the contour.

    Attributes
    ----------
    speeds_mm_s : tuple of int, mm/s
    with_terms, without_terms : tuple of TrackingTest, one per speed, eq. (5) and eq. (4)
    with_pose_m, without_pose_m : tuple of float m, mean Cartesian pose error (encoders) per speed
    largest_force_correction_rad : (n_joints,) rad, largest share of the force terms in the commands
    repeatability_mm : float mm, measured error of test 1 minus that of test 2 (absolute)
    """

    speeds_mm_s: tuple[int, ...]
    with_terms: tuple[TrackingTest, ...]
    without_terms: tuple[TrackingTest, ...]
    with_pose_m: tuple[float, ...]
    without_pose_m: tuple[float, ...]
    largest_force_correction_rad: np.ndarray
    repeatability_mm: float

    @property
    def mean_with_mm(self) -> float:
        """mm, mean measured radial error with the force terms."""
        return float(np.array([t.measured_mm for t in self.with_terms]).mean())

    @property
    def mean_without_mm(self) -> float:
        """mm, mean measured radial error without the force terms."""
        return float(np.array([t.measured_mm for t in self.without_terms]).mean())

    @property
    def relative_change(self) -> float:
        """Relative change of the mean measured error that the force terms bring (negative: better)."""
        return float(self.mean_with_mm / self.mean_without_mm - 1.0)

    def table(self) -> dict:
        """The comparison in the JSON's layout (mm, urad)."""
        out: dict[str, object] = {"speeds_mm_s": list(self.speeds_mm_s)}
        for key, tests, pose in (("with_force_terms", self.with_terms, self.with_pose_m), ("without_force_terms", self.without_terms, self.without_pose_m)):
            out[f"{key}_mm"] = [t.measured_mm for t in tests]
            out[f"{key}_true_mm"] = [t.true_mm for t in tests]
            out[f"{key}_pose_mm"] = [v * 1e3 for v in pose]
        out["mean_with_mm"] = self.mean_with_mm
        out["mean_without_mm"] = self.mean_without_mm
        out["relative_change"] = self.relative_change
        out["largest_force_correction_urad"] = (self.largest_force_correction_rad * 1e6).tolist()
        out["repeatability_mm"] = self.repeatability_mm
        return out


@dataclass(frozen=True)
class ContactNoise:
    """Measurement noise of the contact robot: ``encoder_counts`` (counts), ``force_N`` (N), ``torque_N_m`` (N m)."""

    encoder_counts: float
    force_N: float
    torque_N_m: float


@dataclass(frozen=True, eq=False)
class Table3Result:
    """Section 4 on the simulated robot: Table 3, Figure 7 and the force terms.

    Attributes
    ----------
    rows : tuple of Table3Row, the seven tests
    evaluation : TrackingEvaluation of the seven tests (test 1 the reference)
    force_terms : ForceTerms
    training : tuple of LearnedPath, the training paths in contact
    feedforward : Feedforward, eq. (5) (``n_f = 7``), used in tests 1-5
    feedforward_positions_only : Feedforward, eq. (4), trained on the same data
    contact : ContourContact, the set-up (with its sensor)
    noise : ContactNoise
    q_des : dict, speed mm/s -> (N, 6) rad, the tracking paths
    limited : tuple of str, what :func:`pathlearn.learning.within_limits` did to the commands
    iterations : int, learning iterations of each training path
    """

    rows: tuple[Table3Row, ...]
    evaluation: TrackingEvaluation
    force_terms: ForceTerms
    training: tuple[LearnedPath, ...]
    feedforward: Feedforward
    feedforward_positions_only: Feedforward
    contact: ContourContact
    noise: ContactNoise
    q_des: dict
    limited: tuple[str, ...]
    iterations: int

    def table(self) -> list[dict]:
        """The seven rows in the paper's layout (mm)."""
        return [row.table() for row in self.rows]

    @property
    def figure7_angle(self) -> np.ndarray:
        """(M,) rad, contour angles of :attr:`figure7_mm` (from world x towards world y)."""
        return self.evaluation.angle

    @property
    def figure7_speeds(self) -> tuple[int, ...]:
        """mm/s of the rows of :attr:`figure7_mm`."""
        return tuple(self.rows[t - 1].speed_mm_s for t in FIGURE7_TESTS)

    @property
    def figure7_mm(self) -> np.ndarray:
        """(3, M) mm, ``|sensed - measured radial position|`` along the contour for the tests
        :data:`~pathlearn.reports.contact_setup.FIGURE7_TESTS` (31, 125 and 375 mm/s): Figure 7 of the paper."""
        return self.evaluation.figure7_mm[[t - 1 for t in FIGURE7_TESTS]]


@dataclass(frozen=True, eq=False)
class PaperPathOurs:
    """Beyond the paper: Table 1's circle or a row of Table 2 with eq. (4) and with ours.

    Attributes
    ----------
    paper_table : str, ``"Table 1"`` or ``"Table 2"``
    path : str, the paper's name of the path
    speed_mm_s : int, mm/s
    eq4 : PathErrors, from the encoders: the paper's feedforward, the run of Table 1's last column
        or of the Table 2 row
    ours : PathErrors, from the encoders: the same path with ours
    paper_mm : float mm, the paper's mean Cartesian pose error with its feedforward (eq. 4)
    """

    paper_table: str
    path: str
    speed_mm_s: int
    eq4: PathErrors
    ours: PathErrors
    paper_mm: float

    def table(self) -> dict:
        """The row in the JSON's layout: ``table``, ``path``, ``speed_mm_s`` and the mean Cartesian
        pose errors (encoders) ``eq4_mm``, ``ours_mm`` and ``paper_mm``."""
        return {
            "table": self.paper_table,
            "path": self.path,
            "speed_mm_s": self.speed_mm_s,
            "eq4_mm": self.eq4.pose_mean * 1e3,
            "ours_mm": self.ours.pose_mean * 1e3,
            "paper_mm": self.paper_mm,
        }


@dataclass(frozen=True, eq=False)
class SuitePathOurs:
    """Beyond the paper: a test path of :data:`pathlearn.reports.generalization.SUITE` without
    a feedforward, with eq. (4) and with ours, each on a fresh robot of the path's seed.

    Attributes
    ----------
    path : str, what the path is and where (``Case.shape``)
    speed_mm_s : int, mm/s
    payload_kg : float kg, of the robot that ran it (the feedforwards were trained with 15 kg)
    q_des : (N, 6) rad, the desired joint angles
    without, eq4, ours : PathErrors, from the encoders (the paper's criterion)
    """

    path: str
    speed_mm_s: int
    payload_kg: float
    q_des: np.ndarray
    without: PathErrors
    eq4: PathErrors
    ours: PathErrors

    def table(self) -> dict:
        """The row in the JSON's layout: ``path``, ``speed_mm_s``, ``payload_kg`` and the mean
        Cartesian pose errors (encoders) ``without_mm``, ``eq4_mm`` and ``ours_mm``."""
        return {
            "path": self.path,
            "speed_mm_s": self.speed_mm_s,
            "payload_kg": self.payload_kg,
            "without_mm": self.without.pose_mean * 1e3,
            "eq4_mm": self.eq4.pose_mean * 1e3,
            "ours_mm": self.ours.pose_mean * 1e3,
        }


@dataclass(frozen=True, eq=False)
class BeyondThePaper:
    """Beyond the paper: ours, the general feedforward, next to eq. (4), trained on the same path.

    Attributes
    ----------
    feedforward : Feedforward, ours: ``Feedforward(**demo.OURS)`` fitted to the training path's
        learned commands with ``prior_runs=`` the identification run
    paper_paths : tuple of PaperPathOurs, Table 1's circle, then every row of Table 2
    test_paths : tuple of SuitePathOurs, the test paths of the suite
    limited : tuple of str, what :func:`pathlearn.learning.within_limits` did to ours' commands
        on the paper's paths and to both feedforwards' commands on the test paths
    """

    feedforward: Feedforward
    paper_paths: tuple[PaperPathOurs, ...]
    test_paths: tuple[SuitePathOurs, ...]
    limited: tuple[str, ...]

    def table(self) -> dict[str, list]:
        """``paper_paths`` and ``test_paths`` as lists of rows (mm), ``limited`` as a list."""
        return {
            "paper_paths": [r.table() for r in self.paper_paths],
            "test_paths": [r.table() for r in self.test_paths],
            "limited": list(self.limited),
        }


@dataclass(frozen=True, eq=False)
class TrueAccuracyRow:
    """True accuracy: a row of Table 2 with the paper's feedforward and with the tracker-trained one.

    Attributes
    ----------
    path : str, the paper's name of the path
    speed_mm_s : int, mm/s
    encoder_trained : RunErrors, eq. (4) trained on encoder-learned commands (Table 2's own run)
    tracker_trained : RunErrors, ours with its static term, trained on the tracker-learned
        training path, run without the tracker
    """

    path: str
    speed_mm_s: int
    encoder_trained: RunErrors
    tracker_trained: RunErrors

    def table(self) -> dict:
        """The row in the JSON's layout (mean Cartesian pose errors, mm)."""
        return {
            "path": self.path,
            "speed_mm_s": self.speed_mm_s,
            "encoder_trained_true_mm": self.encoder_trained.true.pose_mean * 1e3,
            "tracker_trained_true_mm": self.tracker_trained.true.pose_mean * 1e3,
            "tracker_trained_encoders_mm": self.tracker_trained.encoders.pose_mean * 1e3,
        }


@dataclass(frozen=True, eq=False)
class TrueAccuracy:
    """True accuracy (the paper's outlook): learning from a laser tracker, then removing it.

    Attributes
    ----------
    tracker : dict, the simulated tracker's settings (rate Hz, latency s, noise_std m,
        clock_offset s, clock_drift)
    circle : LearnedPath, Table 1's circle learned from the tracker
    circle_encoders, circle_tracker : RunErrors, Table 1's circle with the encoder-learned
        commands (Table 1's own) and with the tracker-learned ones
    training : LearnedPath, the feedforward's training path learned from the tracker
    training_true_mm : tuple of float mm, the true mean pose error of each of its executions
    feedforward : Feedforward, ours with its static term fitted to ``training`` and ``deflection``
    deflection : pathlearn.sensing.StaticDeflection, the static calibration: the tracker's view of
        the gears' deflection at the rests of a calibration motion
    calibration_s : float s, how long the calibration motion took
    table2 : tuple of TrueAccuracyRow
    limited : tuple of str, what :func:`pathlearn.learning.within_limits` did to its commands
    """

    tracker: dict
    circle: LearnedPath
    circle_encoders: RunErrors
    circle_tracker: RunErrors
    training: LearnedPath
    training_true_mm: tuple[float, ...]
    feedforward: Feedforward
    deflection: StaticDeflection
    calibration_s: float
    table2: tuple[TrueAccuracyRow, ...]
    limited: tuple[str, ...]

    def table(self) -> dict:
        """The JSON's ``true_accuracy`` object (errors in mm)."""
        learned = self.circle.learned
        alignment = learned.history[learned.best_iteration].alignment
        if alignment is None:
            raise ValueError("true_accuracy: its Table 1 circle was not learned from a sensor")
        return {
            "tracker": dict(self.tracker),
            "table1": {
                "path": self.circle.name,
                "speed_mm_s": self.circle.speed_mm_s,
                "encoder_learned": {"true_mm": self.circle_encoders.true.pose_mean * 1e3, "encoders_mm": self.circle_encoders.encoders.pose_mean * 1e3},
                "tracker_learned": {
                    "true_mm": self.circle_tracker.true.pose_mean * 1e3,
                    "encoders_mm": self.circle_tracker.encoders.pose_mean * 1e3,
                    "sensed_mm": learned.cartesian[learned.best_iteration].pose_mean * 1e3,
                    "iterations": learned.n_iterations,
                    "clock_offset_s": alignment.offset,
                    "clock_drift": alignment.drift,
                },
            },
            "training": {
                "path": f"{self.training.name} at {self.training.speed_mm_s} mm/s",
                "true_mm": list(self.training_true_mm),
            },
            "calibration": {
                "rests": self.deflection.n_rests,
                "duration_s": float(self.calibration_s),
                "deflection_mm": {
                    "mean": float(np.mean(self.deflection.distance)) * 1e3,
                    "max": float(np.max(self.deflection.distance)) * 1e3,
                },
            },
            "table2": [row.table() for row in self.table2],
            "limited": list(self.limited),
        }


@dataclass(frozen=True, eq=False)
class DemoResult:
    """Everything ``pathlearn demo`` measured.

    Attributes
    ----------
    seed : int, seed of the measurement noise and the excitation
    quick : bool, whether the learning ran 5 iterations instead of 20
    kinematics : Kinematics of the simulated robot
    dt : float s, its command period
    model : JointModels, identified from the slow motion with excitation
    identification : Run, that motion executed (the excitation run ours is fitted to as well)
    table1 : Table1Result
    training : LearnedPath, Table 2's first path, whose learned commands trained the feedforward
    feedforward : Feedforward, eq. (4), used in Table 1's last column and in Table 2
    limited : tuple of str, what :func:`pathlearn.learning.within_limits` did to the feedforward's commands
    table2 : tuple of Table2Row
    table3 : Table3Result
    beyond_the_paper : BeyondThePaper, ours on the paper's paths and on the suite's test paths
    true_accuracy : TrueAccuracy, learning from a laser tracker (true errors)
    """

    seed: int
    quick: bool
    kinematics: Kinematics
    dt: float
    model: JointModels
    identification: Run
    table1: Table1Result
    training: LearnedPath
    feedforward: Feedforward
    limited: tuple[str, ...]
    table2: tuple[Table2Row, ...]
    table3: Table3Result
    beyond_the_paper: BeyondThePaper
    true_accuracy: TrueAccuracy
