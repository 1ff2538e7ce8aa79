"""The identified per-joint models of eq. (1), frozen, with exact ``.npz`` + JSON persistence."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from scipy import signal

from .. import _npzfile
from .._validation import as_count, as_signal, as_stride, as_vector, check_dt, readonly
from ..errors import ShapeError

__all__ = ["JointModels", "Selection", "FORMAT_VERSION"]

#: Version of the saved layout; :meth:`JointModels.load` refuses other versions.
FORMAT_VERSION = 1
_UNITS = {"dt": "s", "command_dt": "s", "g": "rad/rad", "g0": "rad", "noise_std": "rad", "n_t": "samples of dt"}


@dataclass(frozen=True, eq=False)
class Selection:
    """How one joint's model order was chosen: the Bayesian information criterion (BIC) of every
    candidate, all fitted by least squares to the same targets.

    Attributes
    ----------
    n_t_candidates, n_g_candidates : tuple of int
        What was searched; a single value means the caller gave it.
    criterion : (len(n_t_candidates), len(n_g_candidates)) array
        ``n log(RSS / n) + (n_g + 1) log n`` of each candidate; the chosen one is its minimum.
    n_samples : int, number of equations each candidate was fitted to
    condition : float, condition number of the correlation matrix of the commands' lags over the
        largest candidate window (how well the data excite the model; see ``identify``)
    """

    n_t_candidates: tuple[int, ...]
    n_g_candidates: tuple[int, ...]
    criterion: np.ndarray
    n_samples: int
    condition: float

    def __post_init__(self):
        object.__setattr__(self, "n_t_candidates", tuple(as_count("n_t_candidates", v) for v in self.n_t_candidates))
        object.__setattr__(self, "n_g_candidates", tuple(as_count("n_g_candidates", v, minimum=1) for v in self.n_g_candidates))
        crit = np.array(self.criterion, dtype=np.float64)
        expected = (len(self.n_t_candidates), len(self.n_g_candidates))
        if crit.shape != expected:
            raise ShapeError(f"criterion: expected shape {expected}, got {crit.shape}")
        object.__setattr__(self, "criterion", readonly(crit))

    @property
    def chosen(self) -> tuple[int, int]:
        """(n_t, n_g) with the smallest criterion."""
        i, k = np.unravel_index(int(np.argmin(self.criterion)), self.criterion.shape)
        return self.n_t_candidates[i], self.n_g_candidates[k]

    @property
    def at_bound(self) -> bool:
        """True if a searched n_g ended at the top of its range: a longer window may fit better."""
        return len(self.n_g_candidates) > 1 and self.chosen[1] == max(self.n_g_candidates)

    @property
    def n_t_at_bound(self) -> bool:
        """True if a searched n_t ended at the top of its range: the dead time may be longer."""
        return len(self.n_t_candidates) > 1 and self.chosen[0] == max(self.n_t_candidates)

    def describe(self) -> str:
        """One line, e.g. ``n_t = 3 (BIC over 0..10), n_g = 7 (BIC over 1..20)``."""

        def part(name, value, cands):
            how = "given" if len(cands) == 1 else f"BIC over {min(cands)}..{max(cands)}"
            return f"{name} = {value} ({how})"

        n_t, n_g = self.chosen
        text = f"{part('n_t', n_t, self.n_t_candidates)}, {part('n_g', n_g, self.n_g_candidates)}"
        return text + "".join(f", at the top of the {what} range" for what, hit in (("n_t", self.n_t_at_bound), ("n_g", self.at_bound)) if hit)


@dataclass(frozen=True, eq=False)
class JointModels:
    """Per-joint models of eq. (1): ``y(k + n_t + 1) = g0 + sum_{i=1}^{n_g} g_i u(k - i + 1)``.

    Indices count samples of the model period ``dt``, which is ``stride`` command periods.

    Attributes
    ----------
    dt : float, s, the model's sample period (the learning period)
    command_dt : float, s, the robot's command period the data were recorded at
    n_t : tuple of int, dead time of each joint, samples of ``dt``
    g : tuple of (n_g,) read-only arrays, rad/rad, the impulse response ``g_1 .. g_ng`` per joint
    g0 : (n_joints,) rad, bias of each joint
    noise_std : (n_joints,) rad, standard deviation of the residuals of the fit (measurement
        noise plus what the model cannot explain); the learning weights errors with it
    selection : tuple of :class:`Selection`, how each joint's order was chosen (empty when the
        model was written by hand)
    joint_names : tuple of str
    """

    dt: float
    command_dt: float
    n_t: tuple[int, ...]
    g: tuple[np.ndarray, ...]
    g0: np.ndarray
    noise_std: np.ndarray
    selection: tuple[Selection, ...] = ()
    joint_names: tuple[str, ...] = field(default=())

    def __post_init__(self):
        command_dt = check_dt("command_dt", self.command_dt)
        dt = check_dt("dt", self.dt)
        as_stride("dt", dt, command_dt)
        n_t = tuple(as_count(f"n_t[{j}]", v) for j, v in enumerate(self.n_t))
        n = len(n_t)
        if n == 0:
            raise ShapeError("n_t: expected at least one joint, got none")
        if len(self.g) != n:
            raise ShapeError(f"g: expected {n} impulse responses (one per joint, like n_t), got {len(self.g)}")
        g = tuple(readonly(as_vector(f"g[{j}]", gj, item="tap")) for j, gj in enumerate(self.g))
        for j, gj in enumerate(g):
            if gj.size == 0:
                raise ShapeError(f"g[{j}]: expected at least one tap, got none")
        noise = as_vector("noise_std", self.noise_std, size=n, item="joint")
        if np.any(noise < 0):
            raise ValueError(f"noise_std: expected values >= 0, got {noise}")
        selection = tuple(self.selection)
        if selection and (len(selection) != n or not all(isinstance(s, Selection) for s in selection)):
            raise ShapeError(f"selection: expected {n} Selection records or none, got {selection!r}")
        names = tuple(str(s) for s in self.joint_names) or tuple(f"joint {j + 1}" for j in range(n))
        if len(names) != n:
            raise ShapeError(f"joint_names: expected {n} names, got {len(names)}")
        for key, value in (("dt", dt), ("command_dt", command_dt), ("n_t", n_t), ("g", g), ("selection", selection), ("joint_names", names)):
            object.__setattr__(self, key, value)
        object.__setattr__(self, "g0", readonly(as_vector("g0", self.g0, size=n, item="joint")))
        object.__setattr__(self, "noise_std", readonly(noise))

    @property
    def n_joints(self) -> int:
        return len(self.n_t)

    @property
    def n_g(self) -> tuple[int, ...]:
        """Number of impulse-response taps of each joint."""
        return tuple(gj.size for gj in self.g)

    @property
    def stride(self) -> int:
        """``dt / command_dt``: command periods per model sample."""
        return as_stride("dt", self.dt, self.command_dt)

    def predict(self, u) -> np.ndarray:
        """Predicted measurements for commands ``u`` (n_samples, n_joints) rad sampled at ``dt``.

        The run is taken to start at rest at ``u[0]`` (commands before the first sample equal
        ``u[0]``). Returns (n_samples, n_joints) rad.
        """
        u = as_signal("u", u, n_joints=self.n_joints)
        y = np.empty_like(u)
        for j, (gj, n_t) in enumerate(zip(self.g, self.n_t)):
            pad = n_t + gj.size
            padded = np.concatenate([np.full(pad, u[0, j]), u[:, j]])
            response = signal.lfilter(gj, [1.0], padded)
            y[:, j] = self.g0[j] + response[pad - n_t - 1 : pad - n_t - 1 + u.shape[0]]
        return y

    def save(self, path) -> Path:
        """Write the model to ``path`` (``.npz`` appended if missing): arrays plus JSON metadata
        (format version, units, periods, joint names, order selection). Returns the file path."""
        meta = {
            "format": "pathlearn.JointModels",
            "format_version": FORMAT_VERSION,
            "units": _UNITS,
            "dt": self.dt,
            "command_dt": self.command_dt,
            "n_t": list(self.n_t),
            "joint_names": list(self.joint_names),
            "selection": [
                {"n_t_candidates": list(s.n_t_candidates), "n_g_candidates": list(s.n_g_candidates), "n_samples": s.n_samples, "condition": s.condition}
                for s in self.selection
            ],
        }
        arrays = {"g0": self.g0, "noise_std": self.noise_std, **{f"g_{j}": gj for j, gj in enumerate(self.g)}}
        arrays.update({f"criterion_{j}": s.criterion for j, s in enumerate(self.selection)})
        return _npzfile.write(path, meta, arrays)

    @classmethod
    def load(cls, path) -> JointModels:
        """Read a model written by :meth:`save`; the round trip is exact.
        ``path`` is read as given when it is a file, else with ``.npz`` appended.

        Raises ``FileNotFoundError`` for a missing file and :class:`~pathlearn.FormatError`
        (naming the file) for anything wrong in it.
        """
        path, meta, data = _npzfile.read(path, "pathlearn.JointModels", (FORMAT_VERSION,))
        with _npzfile.reading(path):
            n = len(meta["n_t"])
            selection = tuple(
                Selection(s["n_t_candidates"], s["n_g_candidates"], data[f"criterion_{j}"], s["n_samples"], s["condition"])
                for j, s in enumerate(meta["selection"])
            )
            return cls(
                dt=meta["dt"],
                command_dt=meta["command_dt"],
                n_t=tuple(meta["n_t"]),
                g=tuple(data[f"g_{j}"] for j in range(n)),
                g0=data["g0"],
                noise_std=data["noise_std"],
                selection=selection,
                joint_names=tuple(meta["joint_names"]),
            )
