r"""Parameters of the simulated Manutec r3: published mechanics and drives, chosen controller.

Every number of the mechanics and drive trains is the published one (Modelica Standard Library,
``Modelica.Mechanics.MultiBody.Examples.Systems.RobotR3``, from the DFVLR measurements of Otter &
Türk 1988 and Türk 1990; see ``shared/reference/manutec-r3.md``). The controller and interface
values are ours, chosen so that the simulated robot behaves like the paper's (Lange & Hirzinger
1994): the reasons are given below.

Frames
------
The chain below (``joint_offsets``, ``joint_axes``) is the one description of the geometry: the
DH table that ``robot.kinematics`` reports is derived from it
(:func:`pathlearn.kinematics.manutec_r3.dh_from_chain`; the defaults give exactly
:data:`pathlearn.kinematics.MANUTEC_R3_DH`), and a chain that table's layout cannot express is
refused. The Modelica chain is y-up. It is expressed here in pathlearn's world frame (base at the
origin, z up, x forward, ROS REP 103) by the proper rotation
``(x, y, z) = (z_m, x_m, y_m)``: Modelica's y axis becomes z, its x axis becomes y. Joint
angles keep their meaning (the rotation preserves the sense of every joint axis), so ``q`` equals
the DH table's ``q`` of :mod:`pathlearn.kinematics`. Offsets, centres of mass and inertias below
are the published values after that rotation; inertias are about the centre of mass in the
joint frame (which is parallel to the world at ``q = 0``), unlisted diagonal entries 0.001 kg m²
as in Modelica.

=====  ======================  ====  =========================================================
joint  offset [m] (ours)       axis  body after the joint: mass [kg], COM [m], inertia [kg m²]
=====  ======================  ====  =========================================================
1      (0, 0, 0.351)           z     1; (0, 0, 0); Izz 1.16
2      (0.3, 0, 0.324)         y     56.5; (0, 0.172, 0.205); Ixx 2.73, Iyy 2.58, Izz 0.64,
                                     Iyz -0.46
3      (0, 0, 0.65)            y     26.4; (0, 0.064, -0.034); Ixx 0.413, Iyy 0.279, Izz 0.245,
                                     Iyz -0.070
4      (-0.155, 0, 0.414)      z     28.7; (0, 0, 0); Ixx 1.67, Iyy 1.67, Izz 0.081
5      (0, 0, 0.186)           y     5.2; (0, 0, 0); Ixx 1.53, Iyy 1.25, Izz 0.81
6      (0, 0, 0.125)           z     0.5; (0.05, 0.05, 0.05); all 0.001
load   in the flange frame     -     15; (-0.1, -0.1, 0.25), Modelica's (0.1, 0.25, 0.1)
=====  ======================  ====  =========================================================

Drive trains (axis 1..6), all published
---------------------------------------
===============================  ======  ======  ======  ======  ======  ======
quantity                         1       2       3       4       5       6
===============================  ======  ======  ======  ======  ======  ======
gear ratio i                     -105    210     60      -99     79.2    -99
motor inertia J [kg m²]          1.3e-3  1.3e-3  1.3e-3  1.6e-4  1.8e-4  4.3e-5
torque constant k [N m/A]        1.1616  1.1616  1.1616  0.2365  0.2608  0.0842
current loop w [rad/s]           4590    5500    5500    6250    6250    7400
current loop damping D           0.6     0.6     0.6     0.55    0.55    0.27
gear spring c [N m/rad, motor]   43      8       58      rigid   rigid   rigid
gear damping d [N m s/rad]       0.005   0.01    0.04    -       -       -
friction Rv0 [N m]               0.4     0.5     0.7     21.8    30.1    10.9
viscous Rv1 [N m s/rad]          8.1e-4  7.7e-4  1.5e-3  9.8     0.03    3.92
stiction peak                    1       1       1       1.225   1.316   1.541
torque limit [N m, joint side]   945     1890    540     210.7   185.9   75.0
max reference speed [rad/s]      3       1.5     5       3.1     3.1     4.1
max reference accel [rad/s²]     15      15      15      60      60      60
===============================  ======  ======  ======  ======  ======  ======

Friction (``Rv0 + Rv1 |speed|`` when sliding, up to ``peak * Rv0`` when stuck) acts on the motor
side of axes 1-3 and on the joint side of axes 4-6, as in Modelica. The torque limits of axes
1-3 are DFVLR's; those of axes 4-6 are ``k * 9 A * |i|`` (the motors' 9 A). The current
reference is bounded by ``min(current_max, torque_max / (k |i|))``: 7.75 A on axes 1-3, 9 A on
4-6. Speed and acceleration limits are Modelica's maximum reference values and become the
command limits (:class:`pathlearn.JointLimits`).

Controller and interface (ours)
-------------------------------
``kp``
    Position gains (motor side, 1/s): 17, 20, 19, 20, 24, 17. Modelica's cascade uses velocity
    feed-forward and ``kp = 5``; the paper's RCM3 shows trailing errors of about the motion
    covered in 80 ms, which is what a P loop without feed-forward gives: its lag is about
    ``1/kp`` plus ``dead_time + dt`` (the fine interpolation runs one command cycle behind the
    delayed command). With the dead times below the
    best-fit lags of measured against commanded angles are 82, 82, 76, 82, 66, 90 ms (0.4 Hz
    sine), different from joint to joint as in the paper. Axes 1-3 are kept within 6 ms of each
    other so that a horizontal circle (r = 0.15 m at 375 mm/s around :attr:`ManutecR3.home`)
    gives the paper's Table 1 without learning: mean pose error 22.9 mm, path error 1.9 mm,
    trailing error 22.9 mm (paper: 23.1, 2.1, 23.0 mm).
``ks``, ``integral_time``
    Modelica's speed loop (``ks = 0.5 A s/rad``, ``Ts = 0.05 s`` on every axis), unchanged.
``dead_time``
    Seconds from sending a command to the start of its execution: 16, 24, 16, 24, 16, 24 ms
    (two and three RCM3 cycles of 8 ms). Physical times, independent of the command period
    ``dt``; each must be a whole number of servo periods (they are not rounded). The paper
    identifies a few cycles (``n_t = 3``); different values make the joints' delays differ.
``encoder_counts``
    2000 counts per motor revolution (a 500-line encoder with quadrature decoding, usual for
    servo motors of the time): 0.030, 0.015, 0.052, 0.032, 0.040, 0.032 mrad per count on the
    links; at home with the default tool one count moves the TCP by 0.034, 0.014, 0.034,
    0.012, 0.015, 0 mm, below the "about 0.05 mm" the paper reports.
``noise``
    0 rad: an encoder has no analog noise, the quantization is its measurement error. Set it
    to add Gaussian noise (link-side rad, drawn from the seed) before quantization.
``dt``, ``servo_period``
    Command period 8 ms (the RCM3's), servo period 1 ms (1 kHz); ``dt`` may be any whole multiple
    of ``servo_period`` (``substeps = dt / servo_period`` servo periods per command cycle), and
    the physics stays the same. The fine interpolation runs one command cycle behind: the servo
    reference at time ``t`` is the linear interpolation of the commands (row ``k`` sent at
    ``k * dt``) at ``t - dead_time - dt``, ``u[0]`` before the start.
``position_min``, ``position_max``
    Not published; plausible ranges for this arm: +-170, +-135, +-150, +-270, +-120, +-270 deg.
``payload_mass``
    15 kg, Modelica's load, at Modelica's load position: ``payload_com`` is given in the DH flange
    frame (the one ``robot.kinematics`` reports, the tool offset's and the contact sensor's
    ``gripper_com``'s), (-0.1, -0.1, 0.25) m; in the chain's frame of joint 6 (parallel to the
    world at ``q = 0``, turned by 180 deg about the flange axis) it is Modelica's (0.1, 0.1, 0.25).
``seed``
    0; seeds the measurement noise.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from .._validation import as_count, as_positive, as_vector, readonly
from ..errors import ShapeError
from ..kinematics.manutec_r3 import dh_from_chain

_N = 6  #: joints
#: The most servo periods a command period or dead time may span (1000 s at 1 ms; more is a unit error).
_MAX_SERVO_PERIODS = 1_000_000
_N_ELASTIC = 3  #: axes 1-3 have an elastic gear


def _inertia(xx, yy, zz, xy=0.0, xz=0.0, yz=0.0):
    return ((xx, xy, xz), (xy, yy, yz), (xz, yz, zz))


def _param(default, shape, check="real"):
    """A dataclass field with its expected ``shape`` and value ``check`` (see ``_CHECKS``)."""
    return field(default=default, metadata={"shape": shape, "check": check})


_RATIO = (-105.0, 210.0, 60.0, -99.0, 79.2, -99.0)
_TORQUE_CONSTANT = (1.1616, 1.1616, 1.1616, 0.2365, 0.2608, 0.0842)


@dataclass(frozen=True, eq=False)
class ManutecR3Parameters:
    """Every value of the simulated Manutec r3, as data. Defaults and reasons: module docstring.

    Arrays are stored as read-only float64 copies (ints for ``encoder_counts``);
    vectors of six accept a scalar for all axes. Change values with :meth:`replace`.

    Attributes
    ----------
    joint_offsets : (6, 3) m, position of joint i in the frame of joint i - 1 (world for joint 1)
    joint_axes : (6, 3), unit axis of joint i in its frame
    link_masses : (6,) kg, mass of the body after joint i (without payload)
    link_coms : (6, 3) m, its centre of mass in the frame of joint i
    link_inertias : (6, 3, 3) kg m², its inertia about the centre of mass, frame of joint i
    payload_mass : float kg
    payload_com : (3,) m, in the flange frame (DH frame 6 of :attr:`kinematics_table`, the frame of
        ``robot.kinematics`` and of the tool offset)
    payload_inertia : (3, 3) kg m², about the payload's centre of mass, flange axes
    gravity : float m/s², acting along -z
    gear_ratio : (6,), motor angle / joint angle (signed)
    motor_inertia : (6,) kg m²
    torque_constant : (6,) N m/A
    current_loop_w : (6,) rad/s, natural frequency of the current loop w²/(s² + 2 D w s + w²)
    current_loop_damping : (6,), its damping D
    gear_stiffness : (3,) N m/rad, gear spring of axes 1-3, motor side (joint side: times i²)
    gear_damping : (3,) N m s/rad, gear damper of axes 1-3, motor side
    friction_rv0 : (6,) N m, Coulomb friction (motor side on axes 1-3, joint side on 4-6)
    friction_rv1 : (6,) N m s/rad, viscous friction on the same side
    stiction_peak : (6,), static / Coulomb friction ratio (>= 1)
    current_max : (6,) A, motor current limit
    torque_max : (6,) N m, joint-side torque limit
    speed_max : (6,) rad/s, command speed limit
    acceleration_max : (6,) rad/s², command acceleration limit
    position_min, position_max : (6,) rad, command position limits
    kp : (6,) 1/s, position gain (motor side)
    ks : (6,) A s/rad, speed-loop gain
    integral_time : (6,) s, speed-loop integral time
    dead_time : (6,) s, from sending a command to the start of its execution (whole servo periods)
    encoder_counts : (6,) int, counts per motor revolution
    noise : (6,) rad, standard deviation of link-side measurement noise
    dt : float s, command period, a whole multiple of ``servo_period``
    servo_period : float s, period of the servo cascade and of the integration
    seed : int, seed of the measurement noise
    """

    joint_offsets: np.ndarray = _param(
        ((0.0, 0.0, 0.351), (0.3, 0.0, 0.324), (0.0, 0.0, 0.65), (-0.155, 0.0, 0.414), (0.0, 0.0, 0.186), (0.0, 0.0, 0.125)),
        (_N, 3),
    )
    joint_axes: np.ndarray = _param(
        ((0.0, 0.0, 1.0), (0.0, 1.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0)),
        (_N, 3),
        "unit",
    )
    link_masses: np.ndarray = _param((1.0, 56.5, 26.4, 28.7, 5.2, 0.5), (_N,), "positive")
    link_coms: np.ndarray = _param(
        ((0.0, 0.0, 0.0), (0.0, 0.172, 0.205), (0.0, 0.064, -0.034), (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), (0.05, 0.05, 0.05)),
        (_N, 3),
    )
    link_inertias: np.ndarray = _param(
        (
            _inertia(0.001, 0.001, 1.16),
            _inertia(2.73, 2.58, 0.64, yz=-0.46),
            _inertia(0.413, 0.279, 0.245, yz=-0.070),
            _inertia(1.67, 1.67, 0.081),
            _inertia(1.53, 1.25, 0.81),
            _inertia(0.001, 0.001, 0.001),
        ),
        (_N, 3, 3),
        "inertia",
    )
    payload_mass: float = _param(15.0, (), "nonnegative")
    payload_com: np.ndarray = _param((-0.1, -0.1, 0.25), (3,))
    payload_inertia: np.ndarray = _param(_inertia(0.001, 0.001, 0.001), (3, 3), "inertia")
    gravity: float = _param(9.81, (), "nonnegative")
    gear_ratio: np.ndarray = _param(_RATIO, (_N,), "nonzero")
    motor_inertia: np.ndarray = _param((1.3e-3, 1.3e-3, 1.3e-3, 1.6e-4, 1.8e-4, 4.3e-5), (_N,), "positive")
    torque_constant: np.ndarray = _param(_TORQUE_CONSTANT, (_N,), "positive")
    current_loop_w: np.ndarray = _param((4590.0, 5500.0, 5500.0, 6250.0, 6250.0, 7400.0), (_N,), "positive")
    current_loop_damping: np.ndarray = _param((0.6, 0.6, 0.6, 0.55, 0.55, 0.27), (_N,), "positive")
    gear_stiffness: np.ndarray = _param((43.0, 8.0, 58.0), (_N_ELASTIC,), "positive")
    gear_damping: np.ndarray = _param((0.005, 0.01, 0.04), (_N_ELASTIC,), "nonnegative")
    friction_rv0: np.ndarray = _param((0.4, 0.5, 0.7, 21.8, 30.1, 10.9), (_N,), "nonnegative")
    friction_rv1: np.ndarray = _param((0.13 / 160, 0.1 / 130, 0.2 / 130, 9.8, 0.03, 3.92), (_N,), "nonnegative")
    stiction_peak: np.ndarray = _param((1.0, 1.0, 1.0, 26.7 / 21.8, 39.6 / 30.1, 16.8 / 10.9), (_N,), "peak")
    current_max: np.ndarray = _param(9.0, (_N,), "positive")
    torque_max: np.ndarray = _param((945.0, 1890.0, 540.0, *(k * 9.0 * abs(i) for k, i in zip(_TORQUE_CONSTANT[3:], _RATIO[3:]))), (_N,), "positive")
    speed_max: np.ndarray = _param((3.0, 1.5, 5.0, 3.1, 3.1, 4.1), (_N,), "positive")
    acceleration_max: np.ndarray = _param((15.0, 15.0, 15.0, 60.0, 60.0, 60.0), (_N,), "positive")
    position_min: np.ndarray = _param(tuple(np.radians([-170.0, -135.0, -150.0, -270.0, -120.0, -270.0])), (_N,))
    position_max: np.ndarray = _param(tuple(np.radians([170.0, 135.0, 150.0, 270.0, 120.0, 270.0])), (_N,))
    kp: np.ndarray = _param((17.0, 20.0, 19.0, 20.0, 24.0, 17.0), (_N,), "positive")
    ks: np.ndarray = _param(0.5, (_N,), "positive")
    integral_time: np.ndarray = _param(0.05, (_N,), "positive")
    dead_time: np.ndarray = _param((0.016, 0.024, 0.016, 0.024, 0.016, 0.024), (_N,), "nonnegative")
    encoder_counts: np.ndarray = _param(2000, (_N,), "count1")
    noise: np.ndarray = _param(0.0, (_N,), "nonnegative")
    dt: float = _param(0.008, (), "positive")
    servo_period: float = _param(0.001, (), "positive")
    seed: int = _param(0, (), "count")

    def __post_init__(self):
        for f in dataclasses.fields(self):
            object.__setattr__(self, f.name, _checked(f.name, getattr(self, f.name), **f.metadata))
        _ = self._chain_dh  # derived now: refuses a chain the kinematics cannot express
        _servo_periods("dt", self.dt, self.servo_period, minimum=1)
        for j, value in enumerate(self.dead_time):
            _servo_periods(f"dead_time[{j}]", value, self.servo_period, minimum=0)

    def replace(self, **changes) -> ManutecR3Parameters:
        """A copy with the given fields changed (and checked), e.g. ``p.replace(kp=10.0)``."""
        return dataclasses.replace(self, **changes)

    @cached_property
    def _chain_dh(self) -> tuple[dict, np.ndarray]:
        """:func:`~pathlearn.kinematics.manutec_r3.dh_from_chain` of the chain, derived once."""
        table, rotation = dh_from_chain(self.joint_offsets, self.joint_axes)
        return table, readonly(rotation)

    @property
    def kinematics_table(self) -> dict:
        """Classical DH table (d, a, alpha, theta_offset) of the chain; see :func:`~pathlearn.kinematics.manutec_r3.dh_from_chain`."""
        return dict(self._chain_dh[0])

    @property
    def flange_rotation(self) -> np.ndarray:
        """(3, 3), the DH flange frame's axes (columns) in the chain's frame of joint 6."""
        return self._chain_dh[1]

    @property
    def substeps(self) -> int:
        """Servo periods per command period, ``dt / servo_period``."""
        return _servo_periods("dt", self.dt, self.servo_period, minimum=1)

    @property
    def dead_time_steps(self) -> np.ndarray:
        """(6,) int, the dead times in servo periods, ``dead_time / servo_period``."""
        steps = np.array([_servo_periods("dead_time", t, self.servo_period, minimum=0) for t in self.dead_time], dtype=np.int64)
        steps.setflags(write=False)
        return steps

    @property
    def n_elastic(self) -> int:
        """Number of leading axes with an elastic gear (3)."""
        return self.gear_stiffness.size

    @property
    def resolution(self) -> np.ndarray:
        """(6,) rad, joint angle of one encoder count: ``2 pi / (encoder_counts |gear_ratio|)``."""
        return readonly(2 * np.pi / (self.encoder_counts * np.abs(self.gear_ratio)))

    @property
    def current_limit(self) -> np.ndarray:
        """(6,) A, bound of the current reference: ``min(current_max, torque_max / (k |i|))``."""
        return readonly(np.minimum(self.current_max, self.torque_max / (self.torque_constant * np.abs(self.gear_ratio))))


def _checked(name, value, *, shape, check):
    """``value`` as a read-only array of ``shape`` (or a float/int for ``shape == ()``), checked."""
    if check in ("count", "count1"):
        minimum = 1 if check == "count1" else 0
        if shape == ():
            return as_count(name, value, minimum=minimum)
        values = [value] * shape[0] if np.ndim(value) == 0 else list(value)
        if len(values) != shape[0]:
            raise ShapeError(f"{name}: expected {shape[0]} values, got {len(values)}")
        out = np.array([as_count(f"{name}[{i}]", v, minimum=minimum) for i, v in enumerate(values)], dtype=np.int64)
        out.setflags(write=False)
        return out
    if shape == ():
        return as_positive(name, value, allow_zero=check != "positive")
    size = int(np.prod(shape))
    if np.ndim(value) == 0 and len(shape) == 1:
        arr = as_vector(name, value, size=size)
    else:
        raw = np.asarray(value, dtype=np.float64)
        if raw.shape != shape:
            raise ShapeError(f"{name}: expected shape {shape}, got {raw.shape}")
        arr = as_vector(name, raw.ravel(), size=size).reshape(shape)
    _CHECKS[check](name, arr)
    return readonly(arr)


def _servo_periods(name, value, servo_period, *, minimum):
    """``value / servo_period`` (both s) as an int >= ``minimum``; a clear error unless it is whole."""
    ratio = value / servo_period
    whole = "a positive whole" if minimum else "a whole"
    if not ratio <= _MAX_SERVO_PERIODS:  # also inf: round() would overflow
        raise ValueError(f"{name}: expected {whole} multiple of the servo period {servo_period:g} s, at most {_MAX_SERVO_PERIODS:.0e} of them, got {value:g} s")
    steps = round(ratio)
    if steps < minimum or abs(steps * servo_period - value) > 1e-9 * servo_period:
        raise ValueError(f"{name}: expected {whole} multiple of the servo period {servo_period:g} s, got {value:g} s")
    return int(steps)


def _require(name, ok, expected, arr):
    if not np.all(ok):
        raise ValueError(f"{name}: expected {expected}, got {np.round(arr, 6).tolist()}")


_CHECKS = {
    "real": lambda name, a: None,
    "positive": lambda name, a: _require(name, a > 0, "values > 0", a),
    "nonnegative": lambda name, a: _require(name, a >= 0, "values >= 0", a),
    "nonzero": lambda name, a: _require(name, a != 0, "non-zero values", a),
    "peak": lambda name, a: _require(name, a >= 1, "stiction peak factors >= 1", a),
    "unit": lambda name, a: _require(name, np.abs(np.linalg.norm(a, axis=-1) - 1) < 1e-12, "unit vectors", a),
    "inertia": lambda name, a: _require(
        name,
        np.allclose(a, np.swapaxes(a, -1, -2), rtol=0, atol=1e-15) and np.all(np.linalg.eigvalsh(a) > 0),
        "symmetric positive definite inertia matrices",
        a,
    ),
}
