"""The :class:`Path` record: TCP positions and orientations sampled at a fixed period."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .._validation import as_rotation, as_rotations, as_signal, check_dt, readonly

#: Constant tool orientations (tool axes as columns), as in the paper's figures.
ORIENTATIONS = {
    # Figure 6: tool z axis pointing down, tool x forward
    "downside": np.array([[1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, -1.0]]),
    # Figure 1: tool z axis pointing up, tool x backward
    "upside": np.array([[-1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, 1.0]]),
}


def orientation_matrix(orientation) -> np.ndarray:
    """A rotation (3, 3) from ``"downside"``, ``"upside"`` or a rotation matrix (orthonormal to
    :data:`pathlearn._validation.ROTATION_TOLERANCE`, det +1)."""
    if isinstance(orientation, str):
        try:
            return ORIENTATIONS[orientation].copy()
        except KeyError:
            raise ValueError(f"orientation: expected one of {sorted(ORIENTATIONS)} or a (3, 3) rotation, got {orientation!r}") from None
    if orientation is None:
        raise TypeError(f"orientation: expected one of {sorted(ORIENTATIONS)} or a (3, 3) rotation, got None")
    return as_rotation("orientation", orientation)


@dataclass(frozen=True)
class Path:
    """A TCP path sampled every ``dt`` seconds.

    Attributes
    ----------
    dt : float, s
    position : (n_samples, 3) m, world frame
    rotation : (n_samples, 3, 3), tool axes as columns
    name : str, for tables and plots
    """

    dt: float
    position: np.ndarray
    rotation: np.ndarray
    name: str = "path"

    def __post_init__(self):
        if not isinstance(self.name, str):
            raise TypeError(f"name: expected a str, got {type(self.name).__name__}")
        object.__setattr__(self, "dt", check_dt("dt", self.dt))
        p = as_signal("position", self.position, n_joints=3, min_samples=2, column="coordinate")
        R = as_rotations("rotation", self.rotation, p.shape[0])
        object.__setattr__(self, "position", readonly(p))
        # one constant rotation stays a read-only broadcast view of its own copy (no n x 9 floats)
        object.__setattr__(self, "rotation", R if R.strides[0] == 0 else readonly(R))

    @property
    def n_samples(self) -> int:
        return self.position.shape[0]

    @property
    def duration(self) -> float:
        """s, from the first to the last sample."""
        return (self.n_samples - 1) * self.dt

    @property
    def speed(self) -> np.ndarray:
        """(n_samples,) m/s, central differences of the positions."""
        return np.linalg.norm(np.gradient(self.position, self.dt, axis=0), axis=1)

    @property
    def length(self) -> float:
        """m, length of the polyline through the samples."""
        return float(np.linalg.norm(np.diff(self.position, axis=0), axis=1).sum())


def sampled(positions, *, dt: float, orientation="downside", name: str = "sampled") -> Path:
    """A path from off-line programmed TCP positions ``(n_samples, 3)`` m taken every ``dt`` s.

    ``orientation`` is ``"downside"``, ``"upside"``, one rotation ``(3, 3)`` or one per sample
    ``(n_samples, 3, 3)``, each a rotation matrix (a bad one is named by its sample, from 0).
    ``dt`` must be the period of the robot that will follow the path (``robot.dt``).
    """
    p = as_signal("positions", positions, n_joints=3, min_samples=2, column="coordinate")
    R = orientation_matrix(orientation) if isinstance(orientation, str) or orientation is None else as_rotations("orientation", orientation, p.shape[0])
    return Path(dt=dt, position=p, rotation=R, name=name)


def concatenate(*paths: Path, name: str | None = None) -> Path:
    """Join paths end to start; each must begin where the previous one ends, at the same dt."""
    if not paths:
        raise ValueError("paths: expected at least one Path, got none")
    out_p, out_R = [paths[0].position], [paths[0].rotation]
    for i, (prev, nxt) in enumerate(zip(paths[:-1], paths[1:]), start=1):
        if abs(nxt.dt - prev.dt) > 1e-12:
            raise ValueError(f"paths[{i}]: dt {nxt.dt} s differs from the previous path's {prev.dt} s")
        gap = np.linalg.norm(nxt.position[0] - prev.position[-1])
        turn = np.abs(nxt.rotation[0] - prev.rotation[-1]).max()
        if gap > 1e-6 or turn > 1e-6:
            raise ValueError(f"paths[{i}]: starts {gap * 1e3:.3f} mm away from where paths[{i - 1}] ends (expected a continuous path)")
        out_p.append(nxt.position[1:])
        out_R.append(nxt.rotation[1:])
    return Path(dt=paths[0].dt, position=np.concatenate(out_p), rotation=np.concatenate(out_R), name=name or " + ".join(p.name for p in paths))
