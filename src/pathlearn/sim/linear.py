"""A robot made of decoupled per-joint linear plants whose answers are known exactly.

Each joint is a discrete transfer function behind a dead time,

.. math:: y(k) = u(0) + \\big[z^{-(n_t + 1)} B(z) / A(z)\\big]\\,(u - u(0))(k),

so a run starts at rest at ``commands[0]`` (``y = u[0]`` before the first reaction) and, for an
FIR ``B = [g_1 .. g_ng]``, ``A = [1]`` with unit static gain, follows eq. (1) of the paper
exactly: ``y(k + n_t + 1) = sum_i g_i u(k - i + 1)``. Measurements add Gaussian noise and are
then quantized to ``resolution``. Used by the tests and the docs; real robots and the Manutec
simulator implement the same :class:`~pathlearn.PositionControlledRobot` protocol.
"""

from __future__ import annotations

import numpy as np
from scipy import signal

from .._validation import as_count, as_positive, as_seed, as_vector, check_dt, readonly
from ..errors import ShapeError
from ..interfaces import JointLimits, Run

__all__ = ["LinearPlant"]


def _per_joint_coefficients(name: str, value, n_joints: int | None) -> tuple[np.ndarray, ...]:
    """A sequence of per-joint 1-D coefficient arrays (or a 2-D array, one row per joint)."""
    if isinstance(value, np.ndarray) and value.ndim == 2:
        value = list(value)
    if isinstance(value, np.ndarray) or not hasattr(value, "__len__"):
        raise ShapeError(f"{name}: expected one 1-D coefficient array per joint, got {type(value).__name__}")
    rows = tuple(readonly(as_vector(f"{name}[{j}]", row)) for j, row in enumerate(value))
    if not rows or (n_joints is not None and len(rows) != n_joints):
        raise ShapeError(f"{name}: expected {n_joints or 'at least one'} joints, got {len(rows)}")
    return rows


def _per_joint_counts(name: str, value, n_joints: int) -> tuple[int, ...]:
    values = [value] * n_joints if np.ndim(value) == 0 else list(value)
    if len(values) != n_joints:
        raise ShapeError(f"{name}: expected {n_joints} values, got {len(values)}")
    return tuple(as_count(f"{name}[{j}]", v) for j, v in enumerate(values))


class LinearPlant:
    """Decoupled linear joints with dead time, noise and quantization; a ``PositionControlledRobot``.

    Parameters
    ----------
    b : sequence of n_joints 1-D arrays, or (n_joints, n_b) array
        Numerator of each joint in powers of ``z^-1`` *after* the dead time ``n_t + 1``; for an
        FIR plant these are the impulse-response taps ``g_1 .. g_ng`` of eq. (1).
    a : same layout, optional
        Denominator of each joint (``a[j][0]`` must be non-zero); ``None`` for FIR joints.
    n_t : int or sequence of int
        Dead time per joint, samples: the first reaction to ``u(k)`` is seen at ``k + n_t + 1``.
    dt : float, s
        Command and measurement period (default 0.008, the paper's; commands that carry another
        period are refused by :meth:`execute`).
    resolution : float or (n_joints,) rad
        Measurement quantization step (0: none).
    noise_std : float or (n_joints,) rad
        Standard deviation of the Gaussian measurement noise, added before quantization.
    limits : JointLimits, optional
        What may be commanded; default ±π rad, 10 rad/s, 1000 rad/s² on every joint.
    seed : int
        Seed of the noise generator; each :meth:`execute` draws fresh noise from it.

    Raises
    ------
    ValueError
        An unstable or improper joint (``a[j][0] == 0`` or a pole on or outside the unit circle).
    """

    def __init__(self, b, a=None, *, n_t=0, dt=0.008, resolution=0.0, noise_std=0.0, limits=None, seed=0):
        self._b = _per_joint_coefficients("b", b, None)
        n = len(self._b)
        self._a = tuple(readonly(np.ones(1)) for _ in range(n)) if a is None else _per_joint_coefficients("a", a, n)
        for j, den in enumerate(self._a):
            if den[0] == 0:
                raise ValueError(f"a[{j}]: the leading coefficient must be non-zero, got {den}")
            poles = np.roots(den)
            if poles.size and np.max(np.abs(poles)) >= 1.0:
                raise ValueError(f"a[{j}]: joint {j} is not asymptotically stable (pole radius {np.max(np.abs(poles)):.6g} >= 1)")
        self.n_joints = n
        self.n_t = _per_joint_counts("n_t", n_t, n)
        self.dt = check_dt("dt", dt)
        self.resolution = readonly(as_vector("resolution", resolution, size=n))
        self.noise_std = readonly(as_vector("noise_std", noise_std, size=n))
        for name, v in (("resolution", self.resolution), ("noise_std", self.noise_std)):
            if np.any(v < 0):
                raise ValueError(f"{name}: expected values >= 0, got {v}")
        if limits is None:
            limits = JointLimits(np.full(n, -np.pi), np.full(n, np.pi), np.full(n, 10.0), np.full(n, 1000.0))
        if not isinstance(limits, JointLimits) or limits.n_joints != n:
            raise ShapeError(f"limits: expected JointLimits for {n} joints, got {limits!r}")
        self.limits = limits
        self._rng = np.random.default_rng(as_seed("seed", seed))

    @classmethod
    def second_order(cls, natural_frequency, damping, *, n_t, dt=0.008, gain=1.0, n_joints=None, **kwargs):
        """Second-order lags ``gain·w²/(s² + 2Dws + w²)`` discretised with a zero-order hold.

        Parameters
        ----------
        natural_frequency : float or (n_joints,) rad/s
        damping : float or (n_joints,)
        n_t : int or sequence of int, samples of dead time before the (one-sample) hold delay
        dt : float, s
        gain : float or (n_joints,), static gain (1: the joint settles at the command)
        n_joints : int, optional, needed only when every other argument is a scalar (default 1)
        **kwargs : passed on to :class:`LinearPlant` (resolution, noise_std, limits, seed)

        The impulse response is infinite, so an identified FIR model of it is truncated, as for a
        real robot.
        """
        sizes = [np.size(v) for v in (natural_frequency, damping, gain) if np.ndim(v) > 0]
        if np.ndim(n_t) > 0:
            sizes.append(len(n_t))
        n = as_count("n_joints", n_joints, minimum=1) if n_joints is not None else (sizes[0] if sizes else 1)
        w = as_vector("natural_frequency", natural_frequency, size=n)
        zeta = as_vector("damping", damping, size=n)
        k = as_vector("gain", gain, size=n)
        dt = check_dt("dt", dt)
        num, den = [], []
        for j in range(n):
            as_positive(f"natural_frequency[{j}]", w[j])
            as_positive(f"damping[{j}]", zeta[j])
            bz, az, _ = signal.cont2discrete(([k[j] * w[j] ** 2], [1.0, 2 * zeta[j] * w[j], w[j] ** 2]), dt, method="zoh")
            num.append(np.ravel(bz)[1:])  # the hold's own one-sample delay is the "+1" of n_t + 1
            den.append(np.ravel(az))
        return cls(num, den, n_t=n_t, dt=dt, **kwargs)

    @property
    def static_gain(self) -> np.ndarray:
        """(n_joints,), ``B(1) / A(1)`` of each joint."""
        return np.array([b.sum() / a.sum() for b, a in zip(self._b, self._a)])

    def impulse_response(self, n_g: int) -> np.ndarray:
        """(n_joints, n_g), the true taps ``g_1 .. g_ng`` of eq. (1) (response to a unit pulse at
        ``k = 0`` seen at ``k = n_t + 1 .. n_t + n_g``)."""
        n_g = as_count("n_g", n_g, minimum=1)
        pulse = np.zeros(n_g)
        pulse[0] = 1.0
        return np.array([signal.lfilter(b, a, pulse) for b, a in zip(self._b, self._a)])

    def execute(self, commands) -> Run:
        """Run ``commands`` (n_samples, n_joints) rad from rest at ``commands[0]``.

        Raises
        ------
        LimitError
            Before anything is run, if a command leaves :attr:`limits`.
        """
        u = self.limits.check(commands, self.dt, owner="robot.dt")
        x = u - u[0]
        true = np.empty_like(u)
        for j, (b, a, n_t) in enumerate(zip(self._b, self._a, self.n_t)):
            response = signal.lfilter(b, a, x[:, j])
            delay = min(n_t + 1, u.shape[0])
            true[:delay, j] = 0.0
            true[delay:, j] = response[: u.shape[0] - delay]
        true += u[0]
        measured = true + self._rng.standard_normal(u.shape) * self.noise_std
        quantized = self.resolution > 0
        res = np.where(quantized, self.resolution, 1.0)
        measured = np.where(quantized, np.round(measured / res) * res, measured)
        return Run(dt=self.dt, command=u, measured=measured, true=true)
