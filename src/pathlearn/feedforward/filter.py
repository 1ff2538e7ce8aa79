"""Level 3 of the paper (sect. 2.3): the learned feedforward filter of eq. (4), offline and online.

.. math:: u(k) = w(k) + \\sum_{i=1}^{n_w} r_i\\,\\big(w(k + s\\,(n_t + i)) - w(k)\\big)

per joint, with the joint's dead time ``n_t`` and ``s = model.dt / command_dt`` (1 when the model
was identified at the command period). Beyond the last sample the path is held at its last value.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numba import njit

from .._validation import as_count, as_positive, as_signal, as_vector, check_dt, readonly
from ..errors import NotFittedError, ShapeError
from ..identification import JointModels
from ..identification.kalman import estimate

__all__ = ["Feedforward", "FeedforwardStream", "StreamState", "FORMAT_VERSION"]

#: Version of the saved layout; :meth:`Feedforward.load` refuses other versions.
FORMAT_VERSION = 1
#: Random-walk memory of the filter parameters, in multiples of the number of equations.
_MEMORY = 100.0


@njit(cache=True)
def _emit(w, k, newest, r, offsets, out):
    """Command row ``k`` from a buffer ``w`` holding sample ``t`` at row ``t % len(w)``, samples
    after ``newest`` replaced by ``newest`` (the path held). The one formula both the offline and
    the streaming filters use, so they agree exactly."""
    size = w.shape[0]
    for j in range(r.shape[0]):
        wk = w[k % size, j]
        acc = wk
        for i in range(r.shape[1]):
            t = k + offsets[j, i]
            if t > newest:
                t = newest
            acc += r[j, i] * (w[t % size, j] - wk)
        out[j] = acc


@njit(cache=True)
def _apply(w, r, offsets):
    out = np.empty_like(w)
    for k in range(w.shape[0]):
        _emit(w, k, w.shape[0] - 1, r, offsets, out[k])
    return out


@njit(cache=True)
def _push(ring, count, chunk, r, offsets, lookahead, out):
    """Append ``chunk`` rows to the ring buffer (``count`` samples so far); write every command
    whose lookahead has arrived to ``out``; return how many."""
    size = ring.shape[0]
    n_out = 0
    for t in range(chunk.shape[0]):
        newest = count + t
        for j in range(ring.shape[1]):
            ring[newest % size, j] = chunk[t, j]
        k = newest - lookahead
        if k >= 0:
            _emit(ring, k, newest, r, offsets, out[n_out])
            n_out += 1
    return n_out


@dataclass(frozen=True)
class StreamState:
    """A snapshot of a :class:`FeedforwardStream`.

    Attributes
    ----------
    buffer : (lookahead + 1, n_joints) rad, read-only; sample ``t`` sits at row ``t % len(buffer)``
    count : int, samples received since the start of the path
    """

    buffer: np.ndarray
    count: int

    def __post_init__(self):
        object.__setattr__(self, "buffer", readonly(self.buffer))

    @property
    def emitted(self) -> int:
        """Commands already returned: ``max(count - lookahead, 0)``."""
        return max(self.count - (self.buffer.shape[0] - 1), 0)


class FeedforwardStream:
    """Online form of a fitted :class:`Feedforward`: feed desired positions one cycle at a time.

    The command for sample ``k`` is returned once sample ``k + lookahead`` has arrived
    (``lookahead = stride · (max n_t + n_w)`` samples); :meth:`flush` ends the path (held at its
    last value) and returns the rest. Any split of a path into :meth:`step` and :meth:`process`
    calls gives exactly :meth:`Feedforward.apply`. Made by :meth:`Feedforward.stream`.
    """

    def __init__(self, r: np.ndarray, offsets: np.ndarray):
        self._r, self._offsets = r, offsets
        self.lookahead = int(offsets.max())
        self._ring = np.zeros((self.lookahead + 1, r.shape[0]))
        self._count = 0
        self._row = np.empty((1, r.shape[0]))

    @property
    def n_joints(self) -> int:
        return self._r.shape[0]

    @property
    def state(self) -> StreamState:
        return StreamState(self._ring, self._count)

    def reset(self) -> None:
        """Forget the path so far (start a new one)."""
        self._ring[:] = 0.0
        self._count = 0

    def step(self, w_k) -> np.ndarray | None:
        """Take the desired position ``w_k`` (n_joints,) rad of the next sample; return the command
        (n_joints,) rad for sample ``k - lookahead``, or None while the lookahead is filling."""
        sample = as_vector("w_k", w_k, size=self.n_joints)
        n_out = _push(self._ring, self._count, sample[None, :], self._r, self._offsets, self.lookahead, self._row)
        self._count += 1
        return self._row[0].copy() if n_out else None

    def process(self, chunk) -> np.ndarray:
        """Take ``chunk`` (m, n_joints) rad; return the (m', n_joints) commands completed by it."""
        chunk = as_signal("chunk", chunk, n_joints=self.n_joints, min_samples=0)
        out = np.empty_like(chunk)
        n_out = _push(self._ring, self._count, chunk, self._r, self._offsets, self.lookahead, out)
        self._count += chunk.shape[0]
        return out[:n_out]

    def flush(self) -> np.ndarray:
        """End of the path: return the remaining (m, n_joints) commands, the path held at its last
        sample, and reset."""
        first = self.state.emitted
        out = np.empty((self._count - first, self.n_joints))
        for row, k in enumerate(range(first, self._count)):
            _emit(self._ring, k, self._count - 1, self._r, self._offsets, out[row])
        self.reset()
        return out


def _as_paths(name: str, value) -> list:
    return list(value) if isinstance(value, (list, tuple)) else [value]


class Feedforward:
    """The learned feedforward filter of eq. (4), trained on learned commands of one or more paths.

    Parameters
    ----------
    n_w : int
        Number of filter coefficients ``r_1 .. r_nw`` per joint (the paper uses 7).
    prior_std : float
        Prior standard deviation of each ``r_i`` (they are estimated by the recursive Kalman
        filter; the prior keeps nearly collinear regressors of a smooth path in check).

    Attributes (after :meth:`fit`)
    ------------------------------
    r_ : (n_joints, n_w) read-only, the coefficients
    n_t_ : tuple of int, dead time of each joint, model samples
    stride_ : int, command samples per model sample
    command_dt_ : float, s, the command period the filter runs at
    noise_std_ : (n_joints,) rad, residual standard deviation of the fit
    """

    def __init__(self, n_w: int = 7, *, prior_std: float = 1.0):
        self.n_w = n_w
        self.prior_std = prior_std

    @classmethod
    def from_coefficients(cls, r, *, n_t, stride: int = 1, command_dt: float, noise_std=None, prior_std: float = 1.0) -> Feedforward:
        """A fitted filter from known coefficients (e.g. ported from elsewhere or written by hand).

        Parameters
        ----------
        r : (n_joints, n_w) rad/rad
        n_t : sequence of int, dead time of each joint, model samples
        stride : int, command samples per model sample
        command_dt : float, s
        noise_std : (n_joints,) rad, optional (default 0)
        """
        r = np.array(r, dtype=np.float64)
        if r.ndim != 2 or r.shape[1] == 0:
            raise ShapeError(f"r: expected an array of shape (n_joints, n_w), got shape {r.shape}")
        ff = cls(n_w=r.shape[1], prior_std=prior_std)
        ff._set_learned(r, n_t, stride, command_dt, np.zeros(r.shape[0]) if noise_std is None else noise_std)
        return ff

    def _set_learned(self, r, n_t, stride, command_dt, noise_std):
        n = r.shape[0]
        n_t = tuple(as_count(f"n_t[{j}]", v) for j, v in enumerate(n_t))
        if len(n_t) != n:
            raise ShapeError(f"n_t: expected {n} dead times (one per row of r), got {len(n_t)}")
        self.r_ = readonly(as_vector("r", r.ravel()).reshape(r.shape))
        self.n_t_ = n_t
        self.stride_ = as_count("stride", stride, minimum=1)
        self.command_dt_ = check_dt("command_dt", command_dt)
        self.noise_std_ = readonly(as_vector("noise_std", noise_std, size=n))

    def _check_fitted(self):
        if not hasattr(self, "r_"):
            raise NotFittedError("this Feedforward is not fitted yet: call fit(w, u_new, model=...) or Feedforward.load(path)")

    @property
    def offsets_(self) -> np.ndarray:
        """(n_joints, n_w) int, lookahead of every coefficient in command samples, ``stride (n_t + i)``."""
        self._check_fitted()
        return self.stride_ * (np.asarray(self.n_t_)[:, None] + np.arange(1, self.r_.shape[1] + 1))

    @property
    def lookahead_(self) -> int:
        """Command samples of future path the filter needs: ``stride (max n_t + n_w)``."""
        return int(self.offsets_.max())

    def fit(self, w, u_new, *, model: JointModels) -> Feedforward:
        """Estimate ``r`` per joint from desired paths and the commands learned for them.

        Parameters
        ----------
        w : (N, n_joints) rad, or a list of such arrays (one per path)
            Desired positions at the robot's command period ``model.command_dt``.
        u_new : like ``w``
            The learned commands for each path (e.g. ``learn_path(...).commands``).
        model : JointModels
            Gives each joint's dead time and the stride ``model.dt / model.command_dt``.

        Returns
        -------
        self

        Joints that do not move in any path get ``r = 0`` (commands equal to the path).
        """
        n_w = as_count("n_w", self.n_w, minimum=1)
        prior_std = as_positive("prior_std", self.prior_std)
        if not isinstance(model, JointModels):
            raise TypeError(f"model: expected JointModels, got {type(model).__name__}")
        ws, us = _as_paths("w", w), _as_paths("u_new", u_new)
        if len(ws) != len(us) or not ws:
            raise ShapeError(f"u_new: expected {len(ws)} paths like w, got {len(us)}")
        n = model.n_joints
        ws = [as_signal(f"w[{p}]", x, n_joints=n, min_samples=2) for p, x in enumerate(ws)]
        us = [as_signal(f"u_new[{p}]", x, n_joints=n) for p, x in enumerate(us)]
        for p, (x, y) in enumerate(zip(ws, us)):
            if x.shape != y.shape:
                raise ShapeError(f"u_new[{p}]: expected shape {x.shape} like w[{p}], got {y.shape}")
        stride = model.stride
        offsets = stride * (np.asarray(model.n_t)[:, None] + np.arange(1, n_w + 1))
        r, noise = np.empty((n, n_w)), np.empty(n)
        for j in range(n):
            phi = np.concatenate([x[np.minimum(np.arange(x.shape[0])[:, None] + offsets[j], x.shape[0] - 1), j] - x[:, j, None] for x in ws])
            target = np.concatenate([y[:, j] - x[:, j] for x, y in zip(ws, us)])
            r[j], noise[j] = estimate(phi, target, prior_var=np.full(n_w, prior_std**2), memory=np.full(n_w, _MEMORY * target.size))
        self._set_learned(r, model.n_t, stride, model.command_dt, noise)
        return self

    def apply(self, w) -> np.ndarray:
        """Commands (N, n_joints) rad for a whole planned path ``w`` (N, n_joints) rad at ``command_dt_``."""
        self._check_fitted()
        w = as_signal("w", w, n_joints=self.r_.shape[0])
        return _apply(w, self.r_, self.offsets_)

    def stream(self) -> FeedforwardStream:
        """A fresh online filter (see :class:`FeedforwardStream`)."""
        self._check_fitted()
        return FeedforwardStream(self.r_, self.offsets_)

    def save(self, path) -> Path:
        """Write the fitted filter to ``path`` (``.npz`` appended if missing): coefficients plus JSON
        metadata (format version, units, periods, dead times, hyper-parameters)."""
        self._check_fitted()
        path = Path(path)
        path = path if path.suffix == ".npz" else path.with_name(path.name + ".npz")
        meta = {
            "format": "pathlearn.Feedforward",
            "format_version": FORMAT_VERSION,
            "units": {"r": "rad/rad", "command_dt": "s", "noise_std": "rad", "n_t": "model samples"},
            "n_w": self.r_.shape[1],
            "prior_std": float(self.prior_std),
            "n_t": list(self.n_t_),
            "stride": self.stride_,
            "command_dt": self.command_dt_,
        }
        with path.open("wb") as fh:
            np.savez(fh, metadata=np.array(json.dumps(meta)), r=self.r_, noise_std=self.noise_std_)
        return path

    @classmethod
    def load(cls, path) -> Feedforward:
        """Read a filter written by :meth:`save`; the round trip is exact."""
        path = Path(path)
        path = path if path.suffix == ".npz" else path.with_name(path.name + ".npz")
        with np.load(path, allow_pickle=False) as data:
            meta = json.loads(str(data["metadata"]))
            if meta.get("format") != "pathlearn.Feedforward" or meta.get("format_version") != FORMAT_VERSION:
                raise ValueError(f"path: not a pathlearn.Feedforward file of format version {FORMAT_VERSION}: {meta.get('format')!r} {meta.get('format_version')!r}")
            return cls.from_coefficients(
                data["r"], n_t=meta["n_t"], stride=meta["stride"], command_dt=meta["command_dt"], noise_std=data["noise_std"], prior_std=meta["prior_std"]
            )
