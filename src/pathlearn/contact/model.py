r"""The contour, the compliant wrist sensor and their contact (section 4 of the paper).

Geometry
--------
The contour is a vertical cylinder (a disc's rim or a ring's bore) around the vertical axis
through ``centre``, with radius

.. math:: r(\theta) = R + \sum_k a_k \cos(k \theta + \varphi_k)

at the angle ``theta`` about the axis (measured from world x towards world y). The ``a_k`` are
small fixed shape irregularities (a few 0.01 mm: the paper's contour was "circular" but its
sensed deviation "not constant because of irregularities in the circular shape"). The cylinder
is unbounded in height.

The tool centre point (TCP) of the rigid robot, at horizontal distance ``rho`` from the axis,
penetrates the contour by ``g = side * (r(theta) - rho)`` (``side`` +1 when the tool presses on the
outside of the contour, -1 on the inside). Contact is unilateral: only ``g > 0`` gives a force.

Sensor
------
A wrist force/torque sensor at the flange carries the gripper (mass ``gripper_mass`` at
``gripper_com``), whose tip is the TCP. The compliance sits between the gripper and its contact
tip and is given, as in the paper, by two elasticity factors with respect to the contact point:
2.5 N/mm for forces and 0.5 N m/mm for torques. A force ``F`` at the tip, ``r`` from the sensor
origin (``|r| = L``, the tool offset), loads the sensor with ``f = F`` and ``tau = r x F`` and
moves the tip by

.. math:: \delta = f / k_t + (\tau \times r) / (k_r L)

(translation of the compliant element plus its rotation ``tau / (k_r L)`` about the sensor
origin, turning ``r``). Normal to a contact with the tool axis in the tangent plane this is a
spring of ``k = 1 / (1/k_t + L/k_r)``: 1.11 N/mm for L = 0.25 m. The contact force is that of
the potential ``k g^2 / 2`` (``F = -k g grad g``, normal to the contour), plus Coulomb friction
``mu |F|`` against the TCP's sliding velocity, regularised below ``slip_speed``. Its tip, pushed back
by ``delta``, stays on the contour (to first order in ``delta``).

The sensor reads the contact wrench plus the gripper's weight and inertia, ``m (gravity - a)`` at
its centre of mass: the gripper is beyond the measuring element. These acceleration forces do
not deflect the compliant tip, so the evaluation subtracts them before converting the reading
into a deviation (:mod:`pathlearn.contact.evaluation`).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

import numpy as np

from .._validation import as_count, as_positive, as_signal, as_vector, readonly
from ..errors import ShapeError

#: Paper, section 4.2: elasticity of the compliant sensor with respect to the contact point.
TRANSLATIONAL_STIFFNESS = 2500.0  # N/m (2.5 N/mm)
ROTATIONAL_STIFFNESS = 500.0  # N m/m (0.5 N m/mm)

_SIDES = {"outside": 1.0, "inside": -1.0}


def _points(name, value) -> np.ndarray:
    arr = np.asarray(value, dtype=np.float64)
    if arr.ndim == 1:
        arr = arr[None, :]
    return as_signal(name, arr, n_joints=3)


@dataclass(frozen=True, eq=False)
class Contour:
    """A vertical cylindrical contour with small fixed shape irregularities.

    Parameters
    ----------
    centre : (3,) m
        A point on the contour's vertical axis (world frame); its height is where tracking
        paths run.
    radius : float m
        Nominal radius R.
    orders : (K,) int >= 1, optional
        Orders k of the irregularities ``a_k cos(k theta + phi_k)``.
    amplitudes : (K,) m >= 0, optional
    phases : (K,) rad, optional
    side : {"outside", "inside"}
        ``"outside"``: the tool presses on the outer face of a disc (pushed outwards);
        ``"inside"``: on the inner face of a ring (pushed inwards).

    Attributes
    ----------
    sign : float, +1 for ``"outside"``, -1 for ``"inside"``
    """

    centre: np.ndarray
    radius: float
    orders: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=np.int64))
    amplitudes: np.ndarray = field(default_factory=lambda: np.zeros(0))
    phases: np.ndarray = field(default_factory=lambda: np.zeros(0))
    side: str = "outside"

    def __post_init__(self):
        if np.ndim(self.centre) != 1:
            raise ShapeError(f"centre: expected a point of shape (3,), got shape {np.shape(self.centre)}")
        object.__setattr__(self, "centre", readonly(as_vector("centre", self.centre, size=3)))
        radius = as_positive("radius", self.radius)
        object.__setattr__(self, "radius", radius)
        orders = np.atleast_1d(np.asarray(self.orders))
        orders = np.array([as_count(f"orders[{i}]", v.item() if hasattr(v, "item") else v, minimum=1) for i, v in enumerate(orders)], dtype=np.int64)
        orders.setflags(write=False)
        object.__setattr__(self, "orders", orders)
        for name in ("amplitudes", "phases"):
            arr = as_vector(name, np.atleast_1d(np.asarray(getattr(self, name), dtype=np.float64)))
            if arr.size != orders.size:
                raise ShapeError(f"{name}: expected {orders.size} values like orders, got {arr.size}")
            object.__setattr__(self, name, readonly(arr))
        if np.any(self.amplitudes < 0):
            raise ValueError(f"amplitudes: expected values >= 0, got {self.amplitudes.tolist()}")
        if self.amplitudes.sum() > 0.01 * radius or (orders * self.amplitudes).sum() > 0.01 * radius:
            raise ValueError(
                f"amplitudes: expected small irregularities (sum of a_k and of k a_k at most 1 % of the radius {radius} m), "
                f"got sums {self.amplitudes.sum():.3g} m and {(orders * self.amplitudes).sum():.3g} m"
            )
        if self.side not in _SIDES:
            raise ValueError(f"side: expected one of {sorted(_SIDES)}, got {self.side!r}")

    @classmethod
    def irregular(cls, centre, radius: float = 0.125, *, orders=range(2, 9), amplitude: float = 3e-5, seed: int = 0, side: str = "outside") -> Contour:
        """A contour with fixed pseudo-random irregularities.

        Amplitudes are drawn uniformly from ``[amplitude / 3, amplitude]`` (default 0.01-0.03 mm)
        and phases uniformly from ``[0, 2 pi)``, for the given ``orders`` (default 2..8: order 0
        would be a radius change, order 1 a shift of the centre, neither detectable), from
        ``numpy.random.default_rng(seed)``.
        """
        seed = as_count("seed", seed)
        amplitude = as_positive("amplitude", amplitude, allow_zero=True)
        orders = np.asarray(list(orders), dtype=np.int64)
        rng = np.random.default_rng(seed)
        amplitudes = amplitude * rng.uniform(1 / 3, 1.0, orders.size)
        phases = rng.uniform(0.0, 2 * np.pi, orders.size)
        return cls(centre=centre, radius=radius, orders=orders, amplitudes=amplitudes, phases=phases, side=side)

    @property
    def sign(self) -> float:
        return _SIDES[self.side]

    def nominal(self) -> Contour:
        """The same contour without its irregularities: what is known of it in advance."""
        return dataclasses.replace(self, orders=np.zeros(0, dtype=np.int64), amplitudes=np.zeros(0), phases=np.zeros(0))

    def radius_at(self, theta) -> np.ndarray:
        """Contour radius ``r(theta)`` (n,) m at angles ``theta`` (n,) rad."""
        th = np.atleast_1d(np.asarray(theta, dtype=np.float64))
        return self.radius + (self.amplitudes * np.cos(np.multiply.outer(th, self.orders) + self.phases)).sum(axis=-1)

    def slope_at(self, theta) -> np.ndarray:
        """``dr/dtheta`` (n,) m/rad at angles ``theta`` (n,) rad."""
        th = np.atleast_1d(np.asarray(theta, dtype=np.float64))
        return -(self.orders * self.amplitudes * np.sin(np.multiply.outer(th, self.orders) + self.phases)).sum(axis=-1)

    def angle(self, points) -> np.ndarray:
        """Angle (n,) rad of points (n, 3) m about the axis, from world x towards world y."""
        p = _points("points", points)
        return np.arctan2(p[:, 1] - self.centre[1], p[:, 0] - self.centre[0])

    def radial_distance(self, points) -> np.ndarray:
        """Horizontal distance (n,) m of points (n, 3) m from the axis."""
        p = _points("points", points)
        return np.hypot(p[:, 0] - self.centre[0], p[:, 1] - self.centre[1])

    def penetration(self, points) -> np.ndarray:
        """Penetration ``g = side * (r(theta) - rho)`` (n,) m of points (n, 3) m; > 0 means contact."""
        return self.sign * (self.radius_at(self.angle(points)) - self.radial_distance(points))

    def penetration_gradient(self, points) -> np.ndarray:
        """``grad g`` (n, 3) at points (n, 3) m: ``side * (r'(theta) / rho * e_theta - e_rho)``, horizontal."""
        theta, rho = self.angle(points), self.radial_distance(points)
        e_rho = np.column_stack([np.cos(theta), np.sin(theta), np.zeros_like(theta)])
        e_theta = np.column_stack([-np.sin(theta), np.cos(theta), np.zeros_like(theta)])
        return self.sign * ((self.slope_at(theta) / rho)[:, None] * e_theta - e_rho)

    def fourier_coefficients(self) -> tuple[np.ndarray, np.ndarray]:
        """Dense ``A_m, B_m`` (M + 1,) m with ``r(theta) - R = sum_m A_m cos(m theta) + B_m sin(m theta)``."""
        size = int(self.orders.max()) + 1 if self.orders.size else 1
        A, B = np.zeros(size), np.zeros(size)
        np.add.at(A, self.orders, self.amplitudes * np.cos(self.phases))
        np.add.at(B, self.orders, -self.amplitudes * np.sin(self.phases))
        return A, B


@dataclass(frozen=True, eq=False)
class CompliantSensor:
    """A compliant wrist force/torque sensor at the flange with the gripper it carries.

    Parameters
    ----------
    translational_stiffness : float N/m
        Force per deviation of the contact point, 2500 N/m (the paper's 2.5 N/mm).
    rotational_stiffness : float N m/m
        Torque about the sensor origin per deviation of the contact point that the compliant
        element's rotation causes, 500 N m/m (the paper's 0.5 N m/mm).
    gripper_mass : float kg
        Mass beyond the measuring element, 1 kg. Its weight and inertia load the sensor; on the
        simulated robot it counts as part of the payload.
    gripper_com : (3,) m
        Its centre of mass in the flange frame (DH frame 6 of ``robot.kinematics``, the frame of
        the tool offset and of the simulated robot's ``payload_com``), (0, 0, 0.125): halfway to
        the default TCP.
    force_noise, torque_noise : float N, N m
        Standard deviation of white measurement noise on each force and torque component, 0.

    Notes
    -----
    The reading at ``t_k`` is the contact wrench at ``t_k`` plus the gripper's load
    ``m (gravity - a_k)`` at its centre of mass, with ``a_k`` its mean acceleration over the
    sample period ending at ``t_k``: the measuring element averages the inertial load over a
    period (on the simulated robot this hides the current loops' ripple of single servo periods).
    """

    translational_stiffness: float = TRANSLATIONAL_STIFFNESS
    rotational_stiffness: float = ROTATIONAL_STIFFNESS
    gripper_mass: float = 1.0
    gripper_com: np.ndarray = field(default_factory=lambda: np.array([0.0, 0.0, 0.125]))
    force_noise: float = 0.0
    torque_noise: float = 0.0

    def __post_init__(self):
        for name in ("translational_stiffness", "rotational_stiffness"):
            object.__setattr__(self, name, as_positive(name, getattr(self, name)))
        for name in ("gripper_mass", "force_noise", "torque_noise"):
            object.__setattr__(self, name, as_positive(name, getattr(self, name), allow_zero=True))
        object.__setattr__(self, "gripper_com", readonly(as_vector("gripper_com", self.gripper_com, size=3)))

    def normal_stiffness(self, tool_offset) -> float:
        """N/m, stiffness at the contact point normal to a contact in whose tangent plane the tool axis lies.

        ``1 / (1/k_t + L/k_r)`` with ``L = |tool_offset|`` (m), the lever from the sensor origin.
        """
        lever = float(np.linalg.norm(as_vector("tool_offset", tool_offset, size=3)))
        return 1.0 / (1.0 / self.translational_stiffness + lever / self.rotational_stiffness)

    def deviation(self, force, torque, lever) -> np.ndarray:
        """Deviation (n, 3) m of the contact point that a contact wrench produces.

        ``delta = f / k_t + (tau x r) / (k_r |r|)``.

        Parameters
        ----------
        force : (n, 3) N, contact force on the tool (the sensor reading without the gripper's load)
        torque : (n, 3) N m, its moment about the sensor origin
        lever : (n, 3) m, contact point minus sensor origin; all in the same axes
        """
        f, t, r = _points("force", force), _points("torque", torque), _points("lever", lever)
        if not (f.shape == t.shape == r.shape):
            raise ShapeError(f"torque, lever: expected shape {f.shape} like force, got {t.shape} and {r.shape}")
        L = np.linalg.norm(r, axis=1)
        rot = np.cross(t, r) / (self.rotational_stiffness * np.where(L > 0, L, 1.0))[:, None]
        return f / self.translational_stiffness + np.where(L[:, None] > 0, rot, 0.0)


@dataclass(frozen=True, eq=False)
class ContourContact:
    """A contour-tracking set-up: the contour, the wrist sensor, friction and the planned preload.

    Parameters
    ----------
    contour : Contour
    sensor : CompliantSensor, default ``CompliantSensor()`` (the paper's elasticities, 1 kg gripper)
    friction : float
        Coulomb coefficient between tip and contour, 0.1 (a polished tip on metal).
    preload : float m
        Nominal penetration that tracking paths are planned with, 6 mm: 6.7 N normal force with
        the default sensor and tool, so that contact holds through millimetre path errors.
    slip_speed : float m/s
        Friction grows linearly up to its Coulomb value below this sliding speed, 1 mm/s.

    Attributes
    ----------
    path_radius : float m, radius of the planned TCP circle, ``R - side * preload``
    """

    contour: Contour
    sensor: CompliantSensor = field(default_factory=CompliantSensor)
    friction: float = 0.1
    preload: float = 0.006
    slip_speed: float = 1e-3

    def __post_init__(self):
        if not isinstance(self.contour, Contour):
            raise TypeError(f"contour: expected a pathlearn.contact.Contour, got {type(self.contour).__name__}")
        if not isinstance(self.sensor, CompliantSensor):
            raise TypeError(f"sensor: expected a pathlearn.contact.CompliantSensor, got {type(self.sensor).__name__}")
        object.__setattr__(self, "friction", as_positive("friction", self.friction, allow_zero=True))
        preload = as_positive("preload", self.preload)
        if preload >= 0.5 * self.contour.radius:
            raise ValueError(f"preload: expected less than half the contour radius ({self.contour.radius / 2} m), got {preload} m")
        object.__setattr__(self, "preload", preload)
        object.__setattr__(self, "slip_speed", as_positive("slip_speed", self.slip_speed))

    @property
    def path_radius(self) -> float:
        return self.contour.radius - self.contour.sign * self.preload

    def replace(self, **changes) -> ContourContact:
        """A copy with the given fields changed (and checked)."""
        return dataclasses.replace(self, **changes)

    def nominal(self) -> ContourContact:
        """The same set-up on the contour without irregularities (what a planner knows)."""
        return self.replace(contour=self.contour.nominal())

    def force(self, kinematics, q, qd=None) -> np.ndarray:
        """Contact force (n, 3) N on the tool at the TCP for joint angles ``q`` (n, 6) rad.

        ``qd`` (n, 6) rad/s gives the TCP's sliding velocity for friction (default: at rest, no
        friction). The robot is taken rigid: the TCP is ``kinematics.position(q)``.
        """
        q = _joints("q", q)
        p = kinematics.position(q)
        g = self.contour.penetration(p)
        grad = self.contour.penetration_gradient(p)
        k = self.sensor.normal_stiffness(kinematics.tool_offset)
        load = k * np.maximum(g, 0.0)
        force = -load[:, None] * grad
        if qd is not None and self.friction > 0:
            qd = _joints("qd", qd)
            if qd.shape != q.shape:
                raise ShapeError(f"qd: expected shape {q.shape} like q, got {qd.shape}")
            v = np.einsum("nij,nj->ni", kinematics.jacobian(q)[:, :3], qd)
            norm = np.linalg.norm(grad, axis=1)
            n = grad / norm[:, None]
            vt = v - np.einsum("ni,ni->n", v, n)[:, None] * n
            scale = self.friction * load * norm / np.sqrt(np.einsum("ni,ni->n", vt, vt) + self.slip_speed**2)
            force -= scale[:, None] * vt
        return force


def _joints(name, value) -> np.ndarray:
    arr = np.asarray(value, dtype=np.float64)
    if arr.ndim == 1:
        arr = arr[None, :]
    return as_signal(name, arr, n_joints=6)
