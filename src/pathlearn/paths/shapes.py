"""Paths along simple curves, traversed with a rest-to-rest speed profile.

Each curve is a chain of straight and circular segments parametrised by arc length; the speed
profile of :func:`~pathlearn.paths.profile.cycloidal_profile` maps time to arc length. A path
ends with ``settle`` seconds at rest at its last point, so that a lagging robot arrives within
the same run.
"""

from __future__ import annotations

import numpy as np

from .._validation import as_positive, as_vector, check_dt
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
        self.segments: list[tuple[float, callable]] = []

    def line(self, start, end) -> "_Curve":
        start, end = np.asarray(start, float), np.asarray(end, float)
        length = float(np.linalg.norm(end - start))
        if length > 0:
            u = (end - start) / length
            self.segments.append((length, lambda s: start + s[:, None] * u))
        return self

    def arc(self, centre, radius, e1, e2, angle0, sweep) -> "_Curve":
        """Arc from ``angle0`` over ``sweep`` rad (positive: from e1 towards e2)."""
        centre = np.asarray(centre, float)

        def f(s):
            th = angle0 + np.sign(sweep) * s / radius
            return centre + radius * (np.cos(th)[:, None] * e1 + np.sin(th)[:, None] * e2)

        self.segments.append((abs(sweep) * radius, f))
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


def _traverse(curve: _Curve, *, speed, accel, dt, settle, orientation, name) -> Path:
    dt = check_dt("dt", dt)
    settle = as_positive("settle", settle, allow_zero=True)
    s = cycloidal_profile(curve.length, speed, accel, dt)
    s = np.concatenate([s, np.full(int(round(settle / dt)), s[-1])])
    return Path(dt=dt, position=curve(s), rotation=orientation_matrix(orientation), name=name)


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
    """A circle of ``radius`` m around ``center`` (3,) m at ``speed`` m/s.

    ``plane``: ``"horizontal"`` (xy), ``"vertical"`` (yz, facing the robot) or ``"xz"``; the
    start point is at ``start_angle`` rad measured from the plane's first axis towards its
    second; ``accel`` m/s² is the peak tangential acceleration of the start and stop ramps.
    """
    c = as_vector("center", center, size=3)
    r = as_positive("radius", radius)
    turns = as_positive("turns", turns)
    e1, e2 = _plane_axes(plane)
    sweep = 2 * np.pi * turns * (-1.0 if clockwise else 1.0)
    curve = _Curve().arc(c, r, e1, e2, float(start_angle), sweep)
    label = name or f"{plane} circle r={r * 1e3:.0f} mm at {speed * 1e3:.0f} mm/s"
    return _traverse(curve, speed=speed, accel=accel, dt=dt, settle=settle, orientation=orientation, name=label)


def line(
    start, end, speed: float, *, orientation="downside", accel: float = 2.0, dt: float = 0.008, settle: float = 0.5, name: str | None = None
) -> Path:
    """A straight line from ``start`` to ``end`` (3,) m at ``speed`` m/s."""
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
    corner_radius: float = 0.02,
    plane: str = "horizontal",
    orientation="downside",
    accel: float = 2.0,
    dt: float = 0.008,
    settle: float = 0.5,
    name: str | None = None,
) -> Path:
    """A rectangle ``width`` x ``height`` m (along the plane's first and second axis) with
    circular corner blends of ``corner_radius`` m, once round counter-clockwise from the middle
    of its first edge.
    """
    c = as_vector("center", center, size=3)
    w, h = as_positive("width", width), as_positive("height", height)
    rc = as_positive("corner_radius", corner_radius)
    if 2 * rc > min(w, h):
        raise ValueError(f"corner_radius: expected at most half the shorter side ({min(w, h) / 2} m), got {rc} m")
    e1, e2 = _plane_axes(plane)
    hw, hh = w / 2 - rc, h / 2 - rc
    curve = _Curve()
    start = c - (h / 2) * e2
    # four edges, each followed by a quarter-circle corner, counter-clockwise
    corners = [(hw, -hh), (hw, hh), (-hw, hh), (-hw, -hh)]
    point = start
    for i, (cx, cy) in enumerate(corners):
        angle0 = -np.pi / 2 + i * np.pi / 2
        corner_c = c + cx * e1 + cy * e2
        edge_end = corner_c + rc * (np.cos(angle0) * e1 + np.sin(angle0) * e2)
        curve.line(point, edge_end).arc(corner_c, rc, e1, e2, angle0, np.pi / 2)
        point = corner_c + rc * (np.cos(angle0 + np.pi / 2) * e1 + np.sin(angle0 + np.pi / 2) * e2)
    curve.line(point, start)
    label = name or f"{plane} rectangle {w * 1e3:.0f}x{h * 1e3:.0f} mm at {speed * 1e3:.0f} mm/s"
    return _traverse(curve, speed=speed, accel=accel, dt=dt, settle=settle, orientation=orientation, name=label)
