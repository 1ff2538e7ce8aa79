"""Paths along simple curves, traversed with a rest-to-rest speed profile.

Each curve is a chain of straight and circular segments parametrised by arc length; the speed
profile of :func:`~pathlearn.paths.profile.cycloidal_profile` maps time to arc length. A path
ends with ``settle`` seconds at rest at its last point, so that a lagging robot arrives within
the same run.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from .._validation import as_positive, as_vector, check_dt, check_samples
from .path import Path, orientation_matrix
from .profile import cycloidal_profile

#: plane name -> its two in-plane unit axes (world frame)
PLANES = {
    "horizontal": ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0)),
    "xy": ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0)),
    "vertical": ((0.0, 1.0, 0.0), (0.0, 0.0, 1.0)),
    "yz": ((0.0, 1.0, 0.0), (0.0, 0.0, 1.0)),
    "xz": ((1.0, 0.0, 0.0), (0.0, 0.0, 1.0)),
}


def _plane_axes(plane: str) -> tuple[np.ndarray, np.ndarray]:
    try:
        e1, e2 = PLANES[plane]
    except (KeyError, TypeError):
        raise ValueError(f"plane: expected one of {sorted(PLANES)}, got {plane!r}") from None
    return np.array(e1), np.array(e2)


class _Curve:
    """A chain of segments, each ``(length, f)`` with ``f(s) -> (n, 3)`` for local arc length s."""

    def __init__(self):
        self.segments: list[tuple[float, Callable[[np.ndarray], np.ndarray]]] = []

    def line(self, start, end) -> _Curve:
        start, end = np.asarray(start, float), np.asarray(end, float)
        length = float(np.linalg.norm(end - start))
        if length > 0:
            u = (end - start) / length
            self.segments.append((length, lambda s: start + s[:, None] * u))
        return self

    def arc(self, centre, radius, e1, e2, angle0, sweep) -> _Curve:
        """Arc from ``angle0`` over ``sweep`` rad (positive: from e1 towards e2)."""
        centre = np.asarray(centre, float)

        def f(s):
            th = angle0 + np.sign(sweep) * s / radius
            return centre + radius * (np.cos(th)[:, None] * e1 + np.sin(th)[:, None] * e2)

        self.segments.append((abs(sweep) * radius, f))
        return self

    def corner(self, start, tangent, normal, min_radius) -> _Curve:
        """A quarter turn from ``tangent`` to ``normal`` whose curvature rises linearly from 0 to
        ``1 / min_radius`` and falls back (two clothoids): no jump in curvature, hence none in
        the acceleration along the path. The corner's vertex lies ``corner_reach(min_radius)``
        beyond ``start`` along ``tangent``."""
        half = np.pi * min_radius / 2  # each clothoid's length: the turn kappa_max * half / 2 = pi / 4
        s, x, y = _clothoid_pair(half)
        start = np.asarray(start, float)

        def f(q):
            return start + np.interp(q, s, x)[:, None] * tangent + np.interp(q, s, y)[:, None] * normal

        self.segments.append((2 * half, f))
        return self

    @property
    def length(self) -> float:
        return sum(L for L, _ in self.segments)

    def __call__(self, s: np.ndarray) -> np.ndarray:
        ends = np.cumsum([L for L, _ in self.segments])
        idx = np.minimum(np.searchsorted(ends, s, side="right"), len(self.segments) - 1)
        out = np.empty((s.size, 3))
        for i, (L, f) in enumerate(self.segments):
            m = idx == i
            if m.any():
                out[m] = f(np.clip(s[m] - (ends[i] - L), 0.0, L))
        return out


def _clothoid_pair(half: float, n: int = 4001):
    """Arc length and local coordinates (along the entry tangent and the turn side) of a
    symmetric clothoid pair turning by 90 degrees, each clothoid ``half`` m long."""
    s = np.linspace(0.0, 2 * half, n)
    kappa_max = np.pi / (2 * half)
    theta = np.where(s <= half, kappa_max * s**2 / (2 * half), np.pi / 2 - kappa_max * (2 * half - s) ** 2 / (2 * half))
    ds = np.diff(s)
    x = np.concatenate([[0.0], np.cumsum(ds * (np.cos(theta[1:]) + np.cos(theta[:-1])) / 2)])
    y = np.concatenate([[0.0], np.cumsum(ds * (np.sin(theta[1:]) + np.sin(theta[:-1])) / 2)])
    return s, x, y


def corner_reach(min_radius: float) -> float:
    """m, distance from a blended corner's vertex at which the blend of :func:`rectangle` starts."""
    _, x, _ = _clothoid_pair(np.pi * min_radius / 2)
    return float(x[-1])


def _timing(speed, accel, dt, settle, name) -> tuple[float, float, float, float]:
    """The shapes' common arguments, checked (before anything is built)."""
    if name is not None and not isinstance(name, str):
        raise TypeError(f"name: expected a str or None, got {type(name).__name__}")
    return as_positive("speed", speed), as_positive("accel", accel), check_dt("dt", dt), as_positive("settle", settle, allow_zero=True)


def _traverse(curve: _Curve, *, speed, accel, dt, settle, orientation, name) -> Path:
    R = orientation_matrix(orientation)
    s = cycloidal_profile(curve.length, speed, accel, dt)
    n_settle = check_samples("settle", s.size + np.round(settle / dt), what=f"samples with {settle:g} s at rest every {dt:g} s") - s.size
    s = np.concatenate([s, np.full(n_settle, s[-1])])
    return Path(dt=dt, position=curve(s), rotation=R, name=name)


def circle(
    center,
    radius: float,
    speed: float,
    *,
    plane: str = "horizontal",
    turns: float = 1.0,
    start_angle: float = -np.pi / 2,
    clockwise: bool = False,
    orientation="downside",
    accel: float = 2.0,
    dt: float = 0.008,
    settle: float = 0.5,
    name: str | None = None,
) -> Path:
    """A circle of ``radius`` m around ``center`` (3,) m at ``speed`` m/s, sampled every ``dt`` s.

    Parameters
    ----------
    center : (3,) m
    radius : float, m
    speed : float, m/s, cruise speed along the circle
    plane : ``"horizontal"`` (xy), ``"vertical"`` (yz, facing the robot) or ``"xz"``
    turns : float, > 0
    start_angle : float, rad
        Start point, measured from the plane's first axis towards its second.
    clockwise : bool
    orientation : ``"downside"``, ``"upside"`` or a rotation (3, 3), constant along the path
    accel : float, m/s²
        Peak tangential acceleration of the rest-to-rest speed profile's ramps.
    dt : float, s, default 0.008
        Sample period: 8 ms, the Manutec r3's command period. It must be the period of the
        robot that will follow the path (``robot.dt``): a path at another period is refused
        downstream, and resampling is explicit. More than
        :data:`pathlearn._validation.MAX_SAMPLES` samples are refused before allocating.
    settle : float, s
        Time at rest at the last point, appended.
    name : str, optional
        For tables and plots; default built from the arguments.
    """
    speed, accel, dt, settle = _timing(speed, accel, dt, settle, name)
    c = as_vector("center", center, size=3)
    r = as_positive("radius", radius)
    turns = as_positive("turns", turns)
    e1, e2 = _plane_axes(plane)
    if isinstance(start_angle, (bool, np.bool_)) or not isinstance(start_angle, (int, float, np.integer, np.floating)) or not np.isfinite(start_angle):
        raise ValueError(f"start_angle: expected a finite angle in rad, got {start_angle!r}")
    if not isinstance(clockwise, (bool, np.bool_)):
        raise TypeError(f"clockwise: expected True or False, got {clockwise!r}")
    sweep = 2 * np.pi * turns * (-1.0 if clockwise else 1.0)
    curve = _Curve().arc(c, r, e1, e2, float(start_angle), sweep)
    label = name or f"{plane} circle r={r * 1e3:.0f} mm at {speed * 1e3:.0f} mm/s"
    return _traverse(curve, speed=speed, accel=accel, dt=dt, settle=settle, orientation=orientation, name=label)


def line(start, end, speed: float, *, orientation="downside", accel: float = 2.0, dt: float = 0.008, settle: float = 0.5, name: str | None = None) -> Path:
    """A straight line from ``start`` to ``end`` (3,) m at ``speed`` m/s, sampled every ``dt`` s.

    Parameters
    ----------
    start, end : (3,) m, different points
    speed : float, m/s, cruise speed
    orientation : ``"downside"``, ``"upside"`` or a rotation (3, 3), constant along the path
    accel : float, m/s²
        Peak tangential acceleration of the rest-to-rest speed profile's ramps.
    dt : float, s, default 0.008
        Sample period: 8 ms, the Manutec r3's command period. It must be the period of the
        robot that will follow the path (``robot.dt``): a path at another period is refused
        downstream, and resampling is explicit. More than
        :data:`pathlearn._validation.MAX_SAMPLES` samples are refused before allocating.
    settle : float, s
        Time at rest at the last point, appended.
    name : str, optional
        For tables and plots; default built from the arguments.
    """
    speed, accel, dt, settle = _timing(speed, accel, dt, settle, name)
    a, b = as_vector("start", start, size=3), as_vector("end", end, size=3)
    if np.linalg.norm(b - a) == 0:
        raise ValueError("end: expected a point different from start, got the same point")
    curve = _Curve().line(a, b)
    return _traverse(curve, speed=speed, accel=accel, dt=dt, settle=settle, orientation=orientation, name=name or f"line at {speed * 1e3:.0f} mm/s")


def rectangle(
    center,
    width: float,
    height: float,
    speed: float,
    *,
    corner_radius: float = 0.05,
    plane: str = "horizontal",
    orientation="downside",
    accel: float = 2.0,
    dt: float = 0.008,
    settle: float = 0.5,
    name: str | None = None,
) -> Path:
    """A rectangle ``width`` x ``height`` m (along the plane's first and second axis), once round
    counter-clockwise from the middle of its first edge, sampled every ``dt`` s.

    Its corners are curvature-continuous blends (a pair of clothoids each) whose smallest radius
    of curvature is ``corner_radius`` m: the centripetal acceleration rises smoothly to
    ``speed² / corner_radius`` instead of jumping, which a learned correction could only follow
    with a spike in joint acceleration. A blend starts :func:`corner_reach` (about 1.9 times
    ``corner_radius``) before the vertex.

    Parameters
    ----------
    center : (3,) m
    width, height : float, m
    speed : float, m/s, cruise speed
    corner_radius : float, m
    plane : ``"horizontal"`` (xy), ``"vertical"`` (yz) or ``"xz"``
    orientation : ``"downside"``, ``"upside"`` or a rotation (3, 3), constant along the path
    accel : float, m/s²
        Peak tangential acceleration of the rest-to-rest speed profile's ramps.
    dt : float, s, default 0.008
        Sample period: 8 ms, the Manutec r3's command period. It must be the period of the
        robot that will follow the path (``robot.dt``): a path at another period is refused
        downstream, and resampling is explicit. More than
        :data:`pathlearn._validation.MAX_SAMPLES` samples are refused before allocating.
    settle : float, s
        Time at rest at the last point, appended.
    name : str, optional
        For tables and plots; default built from the arguments.
    """
    speed, accel, dt, settle = _timing(speed, accel, dt, settle, name)
    c = as_vector("center", center, size=3)
    w, h = as_positive("width", width), as_positive("height", height)
    rc = as_positive("corner_radius", corner_radius)
    reach = corner_reach(rc)
    if 2 * reach > min(w, h):
        raise ValueError(
            f"corner_radius: expected at most {min(w, h) / 2 / reach * rc:.4g} m for a {w} x {h} m rectangle (the blends must fit the shorter side), got {rc} m"
        )
    e1, e2 = _plane_axes(plane)
    start = c - (h / 2) * e2
    # vertices counter-clockwise from the first edge's end, each with the edge direction leading to it
    vertices = [
        (c + (w / 2) * e1 - (h / 2) * e2, e1),
        (c + (w / 2) * e1 + (h / 2) * e2, e2),
        (c - (w / 2) * e1 + (h / 2) * e2, -e1),
        (c - (w / 2) * e1 - (h / 2) * e2, -e2),
    ]
    curve, point = _Curve(), start
    for vertex, tangent in vertices:
        normal = np.cross(np.cross(e1, e2), tangent)  # the tangent turned by +90 degrees in the plane
        blend_start = vertex - reach * tangent
        curve.line(point, blend_start).corner(blend_start, tangent, normal, rc)
        point = vertex + reach * normal
    curve.line(point, start)
    label = name or f"{plane} rectangle {w * 1e3:.0f}x{h * 1e3:.0f} mm at {speed * 1e3:.0f} mm/s"
    return _traverse(curve, speed=speed, accel=accel, dt=dt, settle=settle, orientation=orientation, name=label)
