"""Level 3 of the paper: the learned feedforward filter of eq. (4) (sect. 2.3) and its force
extension eq. (5) (sect. 4.1), offline and online.

.. math:: u(k) = w(k) + \\sum_{i=1}^{n_w} r_{wi}\\,\\big(w(k + s\\,(n_t + i)) - w(k)\\big)
                + \\sum_{i=1}^{n_f} r_{fi}\\,\\big(\\hat f(k + s\\,(n_t + i)) - f(k)\\big)

per joint, with the joint's dead time ``n_t`` and ``s = model.dt / command_dt`` (1 when the model
was identified at the command period). ``f_hat`` are the predicted contact forces in joint space
(``J^T`` times the wrench, N m, e.g. :func:`pathlearn.contact.predicted_joint_forces`), ``f(k)``
the current force: by default the prediction at ``k`` (planning offline), online possibly the
sensed value. Joint ``j`` uses its own force ``f_j`` (the filters are decoupled like the model).
With ``n_f = 0`` (the default) this is eq. (4); with all forces zero eq. (5) *is* eq. (4): same
coefficients and same commands, to the bit. Beyond the last sample the path and the predicted
forces are held at their last values.

Beyond the paper (opt-in, the defaults are the paper's eq. 4): ``prior="model"`` centres the prior
of ``r_w`` on the identified model's preview inverse (:func:`preview_inverse`, designed over the
joint's own bandwidth) instead of zero, so that what one training path leaves undetermined (a joint
it never moves, frequencies it never excites) comes from the model, and holds the model's tracking
over that bandwidth within the model's own error on the training paths (see :meth:`Feedforward.fit`):
a correction the training path asks for may not spoil the frequencies it never excites;
``fit(..., prior_runs=run)`` gives the joints that no training path
moves the coefficients fitted to executed runs instead (the identification run moves every
joint); ``n_r > 0`` adds per joint the *reversal* taps

.. math:: \\sum_{i=1}^{n_r} r_{ri}\\,\\overline{\\tanh(v(k + s\\,(n_t + 3 - i)) / v_r)}

on the planned joint speed ``v`` (central differences of ``w``, the path held at both ends),
each averaged over ``2 s + 1`` command samples centred on its tap (with ``direction="held"`` the
joint's direction of motion held through its stops instead of ``tanh(v / v_r)``, which is 0 at
rest): the friction that changes sign when a joint reverses, the residual eq. (4) leaves on the simulated r3 (see
``benchmarks/bench_generalization.py``). By default (``reversal="transient"``) their coefficients
sum to zero: while a joint keeps its direction every tap sees the same sign and they add nothing,
and a reversal's correction ends once the reversal is older than the oldest tap. They are stored
and run as taps on every command sample, ``r_r_`` at ``reversal_offsets_``.

``static="gravity"`` adds per joint a *static term*, a function of the planned pose alone,

.. math:: Y_j(w(k))\\,\\theta_j + b_j

with ``Y_j`` row ``j`` of the gravity regressor (:func:`pathlearn.kinematics.gravity_regressor`)
at the planned position ``w(k)``. It is there for gears that bend under gravity: a joint whose
gear has stiffness ``k_j`` deflects by its gravity torque over ``k_j``, which is linear in the
links' masses and first moments ``pi`` (``theta_j = -pi / k_j``), and a robot that
follows the path exactly, as an external sensor sees it, needs commands that much ahead of the
path. The differences of eq. (4) cannot carry such a pose-dependent offset; ``theta_j`` and the
constant ``b_j`` are estimated with the other coefficients, and the term then carries the
deflection to paths the filter was never trained on, where gravity loads the gears differently,
as far as the training paths determine it: one path leaves many combinations of the link
parameters open, and a zero prior keeps them small (see ``static_prior_std``; on the simulated
r3, ``benchmarks/bench_static.py``). A static calibration, the sensor's view of the deflection at
rests over the workspace (:mod:`pathlearn.sensing.static`, ``fit(..., deflection=)``), determines
them where its poses were: its estimate is then the prior. Learned from encoder errors alone (the paper's setting)
there is nothing static to learn: the encoders read the motors, which do not see the deflection.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numba import njit

from .. import _npzfile
from .._validation import as_count, as_positive, as_signal, as_table, as_vector, check_dt, check_period, readonly
from ..errors import NotFittedError, PeriodError, ShapeError
from ..estimation import LS_FLOOR, estimate
from ..identification import JointModels
from ..interfaces import TimeSeries
from ..kinematics import GRAVITY, Kinematics
from ..kinematics.gravity import N_LINKS, gravity_regressor, lever_bound, static_term

__all__ = [
    "Feedforward",
    "FeedforwardStream",
    "StreamState",
    "FORMAT_VERSION",
    "PRIORS",
    "REVERSALS",
    "DIRECTIONS",
    "STATICS",
    "model_bandwidth",
    "preview_inverse",
]

#: Version of the saved layout; :meth:`Feedforward.load` reads this one, version 3 (no static
#: term), version 2 (no reversal taps either) and version 1 (eq. 4 only).
FORMAT_VERSION = 4
#: The static terms: none (the paper) or gravity through elastic gears (``None`` is ``"none"``).
STATICS = ("none", "gravity")
#: What the prior of the position coefficients is centred on: zero (the paper) or the model's preview inverse.
PRIORS = ("zero", "model")
#: How the reversal taps are fitted: their coefficients summing to zero (a correction that dies out
#: once the reversal has left the window) or free (a ``sign(v)`` offset that stays; round 1).
REVERSALS = ("transient", "level")
#: What the reversal taps read: the sign of the planned speed (``tanh(v / v_r)``, 0 at rest: a stop
#: is half a reversal) or the joint's held direction of motion (a stop is no reversal).
DIRECTIONS = ("speed", "held")
#: Model samples the reversal taps reach beyond the dead time (the newest is ``n_t + _REVERSAL_LEAD``).
_REVERSAL_LEAD = 2
#: The preview inverse's band ends where the joint's normalised model response falls below this
#: (-3 dB, see preview_inverse).
_BAND_EDGE = 1.0 / np.sqrt(2.0)
#: How far the training paths may move the model's tracking over the joint's band, in multiples of
#: the model's own relative error on them (see Feedforward.fit; chosen on the validation sets of
#: benchmarks/bench_generalization.py: the r3 suite and the linear plants' validation frequencies).
_MODEL_ERROR_FACTOR = 10.0
#: Ridge of the preview inverse's normal equations, relative to their mean diagonal.
_RIDGE = 1e-8
#: Frequencies of the preview inverse's design grid, (0, Nyquist].
_N_FREQ = 2048
#: Random-walk memory of the filter parameters, in multiples of the number of equations.
_MEMORY = 100.0
#: rad, a joint whose position range on every path is below this is "at rest" (see fit's prior_runs).
_AT_REST = 1e-3
#: Static regressors (scaled to at most 1, see Feedforward) whose largest magnitude on the paths is
#: below this are zero to rounding (e.g. every column of a joint about the vertical): left at 0.
_NEGLIGIBLE_STATIC = 1e-12
#: The static prior takes centres of mass this share of the arm's reach L off their frames' origins
#: (1/6: the mean DH link length of a six-axis arm; chosen on the suite's validation paths).
_COM_OFFSET = 1.0 / N_LINKS
#: Force regressors whose largest magnitude is below this fraction of the largest force are zero
#: to rounding (e.g. the contact torque on an axis through the contact point): their taps stay 0.
_NEGLIGIBLE_FORCE = 1e-12


@njit(cache=True)
def _held(w, t, newest, j):
    """Sample ``t`` of joint ``j`` from the ring ``w``, the path held before 0 and after ``newest``."""
    if t < 0:
        t = 0
    elif t > newest:
        t = newest
    return w[t % w.shape[0], j]


@njit(cache=True)
def _direction_update(w, d, n, rscale):
    """Held directions of motion (see :func:`_directions`) on the rings ``w`` (positions) and
    ``d`` (directions) once sample ``n`` has arrived: sample ``n - 1``'s final (its central
    difference now known), sample ``n``'s as if the path were held after it (replaced when
    ``n + 1`` arrives). Offline and streaming filters both call this, so they agree exactly."""
    size, dsize = w.shape[0], d.shape[0]
    for j in range(w.shape[1]):
        for t in range(max(n - 1, 0), n + 1):
            before = d[(t - 1) % dsize, j] if t > 0 else 0.0
            change = w[min(t + 1, n) % size, j] - w[max(t - 1, 0) % size, j]
            d[t % dsize, j] = (1.0 if change > 0 else -1.0) if abs(change) * rscale > 1.0 else before


@njit(cache=True)
def _directions(w, rscale):
    """(N, n_joints): per joint the held direction of motion of the path ``w`` (N, n_joints):
    the sign of its central difference ``w(t + 1) - w(t - 1)`` (the path held at both ends)
    where the planned speed exceeds ``v_r`` (``|difference| rscale > 1``, ``rscale = 1 / (2 dt v_r)``),
    else the previous sample's; 0 before the first motion."""
    d = np.zeros_like(w)
    for n in range(w.shape[0]):
        _direction_update(w, d, n, rscale)
    return d


@njit(cache=True)
def _reversal_sign(w, d, t, newest, j, rscale):
    """The sign a reversal tap reads at sample ``t``: ``tanh(rscale (w(t + 1) - w(t - 1)))``
    (``d`` has no rows), or the held direction of motion from the ring ``d`` (0 before the
    start, the last one after ``newest``)."""
    if d.shape[0] == 0:
        return np.tanh(rscale * (_held(w, t + 1, newest, j) - _held(w, t - 1, newest, j)))
    if t < 0:
        return 0.0
    if t > newest:
        t = newest
    return d[t % d.shape[0], j]


@njit(cache=True)
def _emit(w, f, k, newest, r, rf, offsets, current, rr, roffsets, rscale, s, out, d):
    """Command row ``k`` from buffers ``w`` (positions), ``f`` (predicted forces) and ``s`` (the
    static term) holding sample ``t`` at row ``t % len(buffer)``, samples after ``newest``
    replaced by ``newest`` (held), and the current force row ``current`` (n_joints,). The one
    formula both the offline and the streaming filters use, so they agree exactly. Without force
    taps (``rf`` has no columns) it is eq. (4), and zero forces add exact zeros; without reversal
    taps (``rr`` has no columns) and without a static term (``s`` has no columns) nothing else is
    added. A reversal tap at offset ``o`` adds ``rr * tanh(rscale (w(t + 1) - w(t - 1)))`` at
    ``t = k + o``, the path held at both ends, or with held directions (``d``, the ring of
    :func:`_direction_update`, has rows) ``rr`` times the direction held at ``t``; the static
    term ``s(k)`` is added last."""
    size, fsize, ssize = w.shape[0], f.shape[0], s.shape[0]
    for j in range(r.shape[0]):
        wk = w[k % size, j]
        acc = wk
        for i in range(rr.shape[1]):
            t = k + roffsets[j, i]
            acc += rr[j, i] * _reversal_sign(w, d, t, newest, j, rscale)
        for i in range(r.shape[1]):
            t = k + offsets[j, i]
            if t > newest:
                t = newest
            acc += r[j, i] * (w[t % size, j] - wk)
        for i in range(rf.shape[1]):
            t = k + offsets[j, i]
            if t > newest:
                t = newest
            acc += rf[j, i] * (f[t % fsize, j] - current[j])
        if s.shape[1] > 0:
            acc += s[k % ssize, j]
        out[j] = acc


@njit(cache=True)
def _apply(w, f, current, r, rf, offsets, rr, roffsets, rscale, s, held):
    out = np.empty_like(w)
    d = _directions(w, rscale) if held else np.zeros((0, w.shape[1]))
    for k in range(w.shape[0]):
        _emit(w, f, k, w.shape[0] - 1, r, rf, offsets, current[k], rr, roffsets, rscale, s, out[k], d)
    return out


@njit(cache=True)
def _push(ring, fring, sring, count, chunk, fchunk, schunk, current, use_current, r, rf, offsets, rr, roffsets, rscale, lookahead, out, dring):
    """Append ``chunk`` rows (and ``fchunk`` forces when there are force taps, ``schunk`` static
    terms when there is one) to the ring buffers (``count`` samples so far); write every command
    whose lookahead has arrived to ``out``, its current force from ``current`` (one row per
    command) if ``use_current`` else the predicted force of its own sample; return how many.
    With held directions (``dring`` has rows) they are updated as each sample arrives."""
    size, fsize, ssize = ring.shape[0], fring.shape[0], sring.shape[0]
    n_out = 0
    for t in range(chunk.shape[0]):
        newest = count + t
        for j in range(ring.shape[1]):
            ring[newest % size, j] = chunk[t, j]
        if rf.shape[1] > 0:
            for j in range(ring.shape[1]):
                fring[newest % fsize, j] = fchunk[t, j]
        if sring.shape[1] > 0:
            for j in range(ring.shape[1]):
                sring[newest % ssize, j] = schunk[t, j]
        if dring.shape[0] > 0:
            _direction_update(ring, dring, newest, rscale)
        k = newest - lookahead
        if k >= 0:
            cur = current[n_out] if use_current else fring[k % fsize]
            _emit(ring, fring, k, newest, r, rf, offsets, cur, rr, roffsets, rscale, sring, out[n_out], dring)
            n_out += 1
    return n_out


@dataclass(frozen=True)
class StreamState:
    """A snapshot of a :class:`FeedforwardStream`.

    Attributes
    ----------
    buffer : (lookahead + 1 + past, n_joints) rad, read-only; sample ``t`` sits at row
        ``t % len(buffer)`` (``past``: samples before the command's own that reversal taps read)
    count : int, samples received since the start of the path
    forces : (lookahead + 1, n_joints) N m or None, read-only, the predicted forces alike
        (None without force taps)
    lookahead : int or None, samples between a command and the newest sample it needs
        (None: ``len(buffer) - 1``, a filter without past taps)
    static : (lookahead + 1, n_joints) rad or None, read-only, the static term of the recent
        samples alike (None without a static term)
    directions : (len(buffer), n_joints) or None, read-only, the held direction of motion
        (+1, -1 or 0) of the samples in ``buffer``, at the same rows (None unless the reversal
        taps read held directions, ``Feedforward(direction="held")``)
    """

    buffer: np.ndarray
    count: int
    forces: np.ndarray | None = None
    lookahead: int | None = None
    static: np.ndarray | None = None
    directions: np.ndarray | None = None

    def __post_init__(self):
        object.__setattr__(self, "buffer", readonly(self.buffer))
        for name in ("forces", "static", "directions"):
            if getattr(self, name) is not None:
                object.__setattr__(self, name, readonly(getattr(self, name)))

    @property
    def emitted(self) -> int:
        """Commands already returned: ``max(count - lookahead, 0)``."""
        lookahead = self.buffer.shape[0] - 1 if self.lookahead is None else self.lookahead
        return max(self.count - lookahead, 0)


class FeedforwardStream:
    """Online form of a fitted :class:`Feedforward`: feed desired positions (and, with force taps,
    predicted joint forces) one cycle at a time.

    The command for sample ``k`` is returned once sample ``k + lookahead`` has arrived
    (``lookahead = stride · (max n_t + max(n_w, n_f))`` samples); :meth:`flush` ends the path
    (held at its last value) and returns the rest. Each returned command may take the current
    force ``f(k)`` of eq. (5) (e.g. the sensed one) through ``current``, one row per returned
    command; without it the predicted force of sample ``k`` is used. Any split of a path into
    :meth:`step` and :meth:`process` calls gives exactly :meth:`Feedforward.apply`. Made by
    :meth:`Feedforward.stream`. With a static term (``Feedforward(static="gravity")``) each
    sample's term is computed from its own position when it arrives.
    """

    def __init__(self, r: np.ndarray, r_f: np.ndarray, offsets: np.ndarray, command_dt: float, reversal=None, static=None):
        self._r, self._rf, self._offsets = r, r_f, offsets
        n = r.shape[0]
        # reversal taps: (coefficients, offsets, 1 / (2 dt v_r), held directions); none: empty arrays
        if reversal is None:
            reversal = (np.zeros((n, 0)), np.zeros((n, 0), dtype=np.int64), 0.0, False)
        self._rr: np.ndarray = reversal[0]
        self._roffsets: np.ndarray = reversal[1]
        self._rscale: float = float(reversal[2])
        self._held: bool = bool(reversal[3]) and self._rr.shape[1] > 0
        self.command_dt = command_dt
        self.lookahead = _lookahead(offsets, self._roffsets)
        past = max(0, 1 - int(self._roffsets.min())) if self._roffsets.size else 0
        self._ring = np.zeros((self.lookahead + 1 + past, n))
        # the held directions of motion of the samples in _ring (no rows: the taps read tanh of the speed)
        self._dring = np.zeros((self._ring.shape[0] if self._held else 0, n))
        self._fring = np.zeros((self.lookahead + 1, n) if self.n_f else (1, n))
        # static term: (kinematics, r_g, r_0, gravity) of static_term, or None
        self._static = static
        self._sring = np.zeros((self.lookahead + 1, n) if static is not None else (1, 0))
        self._count = 0
        self._row = np.empty((1, n))

    @property
    def n_joints(self) -> int:
        return self._r.shape[0]

    @property
    def n_f(self) -> int:
        """Number of force taps; with 0 the stream takes no forces."""
        return self._rf.shape[1]

    @property
    def state(self) -> StreamState:
        return StreamState(
            self._ring,
            self._count,
            self._fring if self.n_f else None,
            self.lookahead,
            self._sring if self._static is not None else None,
            self._dring if self._held else None,
        )

    def completes(self, n_samples: int) -> int:
        """How many commands the next ``n_samples`` samples complete (rows ``current`` must have)."""
        n_samples = as_count("n_samples", n_samples)
        return max(self._count + n_samples - self.lookahead, 0) - max(self._count - self.lookahead, 0)

    def reset(self) -> None:
        """Forget the path so far (start a new one)."""
        self._ring[:] = 0.0
        self._dring[:] = 0.0
        self._fring[:] = 0.0
        self._sring[:] = 0.0
        self._count = 0

    def _forces(self, name, value, rows):
        """The forces taken with ``rows`` positions: (rows, n_joints) N m (zeros without force taps)."""
        if self.n_f == 0:
            if value is not None:
                raise ValueError(f"{name}: this filter has no force taps (n_f = 0), so it takes no forces; got {type(value).__name__}")
            return np.zeros((rows, self.n_joints))
        if value is None:
            raise ValueError(f"{name}: expected the predicted joint forces (N m) alongside the positions for the n_f = {self.n_f} force taps, got None")
        return value

    def _current(self, current, n_out):
        """(current (n_out, n_joints) N m, True) or, without ``current``, (empty, False)."""
        if current is None:
            return np.zeros((0, self.n_joints)), False
        if self.n_f == 0:
            raise ValueError(f"current: this filter has no force taps (n_f = 0), so it takes no current force; got {type(current).__name__}")
        current = as_signal("current", current, n_joints=self.n_joints, min_samples=0)
        if current.shape[0] != n_out:
            raise ShapeError(f"current: expected {n_out} rows, one per command this call completes, got {current.shape[0]}")
        return current, True

    def step(self, w_k, forces_k=None, *, current=None) -> np.ndarray | None:
        """Take the desired position ``w_k`` (n_joints,) rad of the next sample and, with force
        taps, its predicted joint force ``forces_k`` (n_joints,) N m; return the command
        (n_joints,) rad for sample ``k - lookahead``, or None while the lookahead is filling.

        ``current`` (n_joints,) N m, optional: the current force ``f`` of the returned command's
        sample (e.g. sensed now); only when a command is returned.
        """
        sample = as_vector("w_k", w_k, size=self.n_joints, item="joint")[None, :]
        force = self._forces("forces_k", forces_k, 1)
        if self.n_f:
            force = as_vector("forces_k", force, size=self.n_joints, item="joint")[None, :]
        if current is not None:
            current = as_vector("current", current, size=self.n_joints, item="joint")[None, :]
        cur, use = self._current(current, self.completes(1))
        n_out = self._push(sample, force, cur, use, self._row)
        self._count += 1
        return self._row[0].copy() if n_out else None

    def _static_rows(self, chunk: np.ndarray) -> np.ndarray:
        """The static term (m, n_joints) rad of the validated positions ``chunk`` (no columns without one)."""
        if self._static is None:
            return np.zeros((chunk.shape[0], 0))
        return static_term(self._static[0], chunk, *self._static[1:])

    def _push(self, chunk, force, current, use_current, out) -> int:
        """The compiled :func:`_push` on this stream's buffers and coefficients; returns the commands written to ``out``."""
        return _push(
            self._ring,
            self._fring,
            self._sring,
            self._count,
            chunk,
            force,
            self._static_rows(chunk),
            current,
            use_current,
            self._r,
            self._rf,
            self._offsets,
            self._rr,
            self._roffsets,
            self._rscale,
            self.lookahead,
            out,
            self._dring,
        )

    def process(self, chunk, forces=None, *, current=None) -> np.ndarray:
        """Take ``chunk`` (m, n_joints) rad (and, with force taps, ``forces`` (m, n_joints) N m);
        return the (m', n_joints) commands completed by it (``m' = completes(m)``).

        ``current`` (m', n_joints) N m, optional: the current force of each returned command.
        """
        check_period("chunk", chunk, self.command_dt, owner="the filter's command_dt")
        chunk = as_signal("chunk", chunk, n_joints=self.n_joints, min_samples=0)
        force = self._forces("forces", forces, chunk.shape[0])
        if self.n_f:
            force = as_signal("forces", force, n_joints=self.n_joints, min_samples=0)
            if force.shape != chunk.shape:
                raise ShapeError(f"forces: expected shape {chunk.shape} like chunk, got {force.shape}")
        n_out = self.completes(chunk.shape[0])
        cur, use = self._current(current, n_out)
        out = np.empty_like(chunk)
        n_out = self._push(chunk, force, cur, use, out)
        self._count += chunk.shape[0]
        return out[:n_out]

    def flush(self, *, current=None) -> np.ndarray:
        """End of the path: return the remaining (m, n_joints) commands, the path (and forces)
        held at the last sample, and reset. ``current`` (m, n_joints) N m, optional, as in
        :meth:`process`."""
        first = self.state.emitted
        n_out = self._count - first
        cur, use = self._current(current, n_out)
        out = np.empty((n_out, self.n_joints))
        for row, k in enumerate(range(first, self._count)):
            c = cur[row] if use else self._fring[k % self._fring.shape[0]]
            _emit(
                self._ring,
                self._fring,
                k,
                self._count - 1,
                self._r,
                self._rf,
                self._offsets,
                c,
                self._rr,
                self._roffsets,
                self._rscale,
                self._sring,
                out[row],
                self._dring,
            )
        self.reset()
        return out


def _static_kind(value, *, sensed: bool = False) -> str:
    """``static`` as one of :data:`STATICS` (None is ``"none"``, ``"auto"`` is ``"gravity"`` for
    commands learned from a sensor, ``sensed``); a clear error otherwise."""
    if value == "auto":
        return "gravity" if sensed else "none"
    if value is None or (isinstance(value, str) and value in STATICS):
        return "none" if value is None else value
    raise ValueError(f"static: expected None, 'auto' or one of {STATICS}, got {value!r}")


def _learned_commands(u_new) -> tuple[object, bool]:
    """``u_new`` with each :class:`~pathlearn.LearnResult` replaced by its best commands, and
    whether any of them was learned from a sensor."""
    from ..learning import LearnResult

    if isinstance(u_new, LearnResult):
        return u_new.commands, u_new.sensed
    if isinstance(u_new, (list, tuple)) and any(isinstance(u, LearnResult) for u in u_new):
        return [u.commands if isinstance(u, LearnResult) else u for u in u_new], any(isinstance(u, LearnResult) and u.sensed for u in u_new)
    return u_new, False


def _static_kinematics(kinematics, n_joints: int) -> Kinematics:
    """``kinematics`` if it is a :class:`~pathlearn.kinematics.Kinematics` of ``n_joints`` (6) joints."""
    if not isinstance(kinematics, Kinematics):
        raise TypeError(f"kinematics: expected a pathlearn.kinematics.Kinematics (e.g. robot.kinematics), got {type(kinematics).__name__}")
    if n_joints != 6:
        raise ShapeError(f"kinematics: the static term is for six-joint arms (its gravity regressor), but the filter has {n_joints} joints")
    return kinematics


def _static_scale(kinematics: Kinematics, gravity: np.ndarray) -> np.ndarray:
    """(24,): what the gravity regressor's columns are divided by for the static prior: ``|g| L``
    for the mass columns, their largest magnitude (``L`` bounds every lever,
    :func:`~pathlearn.kinematics.gravity.lever_bound`), and ``|g| L / l`` for the first moments
    (``|g|`` is their largest magnitude, ``l = L / 6``): the prior on a first moment is then
    that on a mass times ``l``, as if centres of mass sat about a mean link length off their
    frames' origins."""
    g = float(np.linalg.norm(gravity))
    reach = max(lever_bound(kinematics), 1e-3)
    per_link = np.array([g * reach, g / _COM_OFFSET, g / _COM_OFFSET, g / _COM_OFFSET])
    return np.tile(per_link, N_LINKS)


def _as_deflections(deflection, n_joints: int) -> list:
    """``deflection`` (a :class:`~pathlearn.sensing.StaticDeflection` or a list of them) checked, as a list."""
    from ..sensing import StaticDeflection

    items = _as_paths(deflection)
    if not items:
        raise ValueError("deflection: expected a StaticDeflection or a non-empty list of them, got an empty list")
    for p, item in enumerate(items):
        name = f"deflection[{p}]" if len(items) > 1 else "deflection"
        if not isinstance(item, StaticDeflection):
            raise TypeError(f"{name}: expected a pathlearn.sensing.StaticDeflection (from static_deflection), got {type(item).__name__}")
        if item.pose.shape[1] != n_joints:
            raise ShapeError(f"{name}: expected poses of {n_joints} joints like the model, got {item.pose.shape[1]}")
    return items


def _calibrated_prior(deflections: list, kinematics: Kinematics, column_scale: np.ndarray, prior_std: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The static coefficients (scaled like the path fit's, with each joint's offset last) given
    the rests of a static calibration: per joint the posterior mean (n, 25) and covariance
    (n, 25, 25) of ``theta`` in ``J(q) delta(q) = FK(q) - p``, ``delta_j = Y_j(q) theta_j + b_j``,
    every joint at once, around the prior ``N(0, prior_std² I)``; the noise of the offsets is the
    least-squares residual's (the rests' spread about the model). Also which regressor columns
    (n, 24) the calibration's poses do not leave at zero."""
    pose = np.concatenate([d.pose for d in deflections])
    offset = np.concatenate([d.offset for d in deflections]).ravel()
    n, m = pose.shape[1], 4 * N_LINKS + 1
    Y = gravity_regressor(kinematics, pose) / column_scale  # (M, n, 24)
    basis = np.concatenate([Y, np.ones(Y.shape[:2] + (1,))], axis=2)  # (M, n, 25)
    J = kinematics.jacobian(pose)[:, :3, :]  # (M, 3, n)
    A = (J[:, :, :, None] * basis[:, None, :, :]).reshape(3 * pose.shape[0], n * m)
    coef, _, rank, _ = np.linalg.lstsq(A, offset, rcond=None)
    rss = float(np.sum((offset - A @ coef) ** 2))
    sigma = max(np.sqrt(rss / max(A.shape[0] - rank, 1)), LS_FLOOR * max(float(np.sqrt(np.mean(offset**2))), LS_FLOOR))
    precision = A.T @ A / sigma**2 + np.eye(n * m) / prior_std**2
    cov = np.linalg.inv(precision)
    mean = cov @ (A.T @ offset) / sigma**2
    blocks = np.arange(n * m).reshape(n, m)
    seen = np.abs(Y).max(axis=0) > _NEGLIGIBLE_STATIC
    return mean.reshape(n, m), np.stack([cov[np.ix_(b, b)] for b in blocks]), seen


def _cov_shape(cov: np.ndarray) -> np.ndarray:
    """``L`` with ``L L' = cov`` (symmetric, positive semi-definite; eigen-decomposed, robust to rounding)."""
    lam, vec = np.linalg.eigh(cov)
    return vec * np.sqrt(np.clip(lam, 0.0, None))


def _lookahead(offsets: np.ndarray, roffsets: np.ndarray) -> int:
    """Command samples of future path the taps need: the largest position/force offset, and one
    beyond the largest reversal offset (its speed is a central difference)."""
    ahead = int(offsets.max()) if offsets.size else 0
    return max(ahead, int(roffsets.max()) + 1) if roffsets.size else ahead


def _as_paths(value) -> list:
    return list(value) if isinstance(value, (list, tuple)) else [value]


def _regressors(x: np.ndarray, base: np.ndarray, offsets: np.ndarray) -> np.ndarray:
    """``x(k + offset_i) - base(k)`` (N, len(offsets)) for one joint's signal ``x`` (N,), the
    signal held at its last sample: the regressors of eq. (4) (``x = base = w``) and of eq. (5)'s
    force block (``x = f_hat``, ``base = f``)."""
    n = x.shape[0]
    return x[np.minimum(np.arange(n)[:, None] + offsets, n - 1)] - base[:, None]


def _band_grid(dt: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The design grid: ``_N_FREQ`` angular frequencies in (0, pi] rad/sample, ``z = e^(j omega)``, and Hz at period ``dt``."""
    omega = np.linspace(np.pi / _N_FREQ, np.pi, _N_FREQ)
    return omega, np.exp(1j * omega), omega / (2 * np.pi * dt)


def _unit_response(g: np.ndarray, n_t: int, z: np.ndarray) -> np.ndarray:
    """``G(z) = sum_l g_l z^-(n_t + l)`` of the taps scaled to unit static gain (eq. 4 cannot change the gain)."""
    gain = float(np.sum(g))
    g = g / gain if gain != 0 else g
    return (z[:, None] ** -(n_t + np.arange(1, g.size + 1))) @ g


def model_bandwidth(model: JointModels) -> np.ndarray:
    """(n_joints,) Hz: each joint's bandwidth, the lowest frequency of the design grid at which its
    model's response (scaled to unit static gain) falls below 1/√2 (-3 dB); the Nyquist frequency
    ``1 / (2 model.dt)`` if it never does (e.g. a pure dead time)."""
    if not isinstance(model, JointModels):
        raise TypeError(f"model: expected JointModels, got {type(model).__name__}")
    _, z, freq = _band_grid(model.dt)
    out = np.empty(model.n_joints)
    for j, (g, n_t) in enumerate(zip(model.g, model.n_t)):
        below = np.flatnonzero(np.abs(_unit_response(g, n_t, z)) < _BAND_EDGE)
        out[j] = freq[below[0]] if below.size else freq[-1]
    return out


def _design_rows(g: np.ndarray, n_t: int, n_w: int, z: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``A`` (n_freq, n_w) and ``b`` (n_freq,) with ``1 - G R = b - A r`` on the grid ``z``: the model
    tracking error of eq. (4)'s coefficients ``r`` (``R(z) = 1 + sum_i r_i (z^(n_t + i) - 1)``)."""
    G = _unit_response(g, n_t, z)
    return G[:, None] * (z[:, None] ** (n_t + np.arange(1, n_w + 1)) - 1.0), 1.0 - G


def preview_inverse(model: JointModels, n_w: int = 7, *, bandwidth=None) -> np.ndarray:
    """The model's preview inverse: coefficients ``r_w`` (n_joints, n_w) rad/rad of eq. (4) that
    make each joint's model of eq. (1) follow a path best, by least squares over a path spectrum.

    At the model period, eq. (4) is ``R(z) = 1 + sum_i r_i (z^(n_t + i) - 1)`` and the model
    ``G(z) = sum_l g_l z^-(n_t + l)`` (its taps scaled to unit static gain, which eq. 4 cannot
    change). The coefficients minimise ``sum_w S(w) |1 - G(w) R(w)|²`` on 2048 frequencies in
    (0, pi] (with a ridge of 1e-8 of the normal equations' mean diagonal) for the spectrum of a path whose acceleration is white up to ``bandwidth`` Hz and
    falls with the fourth power beyond, ``S(w) = w^-4 / (1 + (f / bandwidth)^4)``. For a pure
    dead time (``g = [1]``) this is the exact inverse ``r = (1, 0, ..., 0)`` (up to the ridge: a few 1e-4).

    Parameters
    ----------
    model : JointModels
    n_w : int, coefficients per joint
    bandwidth : float Hz or (n_joints,) Hz, optional
        Default: each joint's own bandwidth (:func:`model_bandwidth`, where its model falls to
        -3 dB): a path faster than that is beyond what the joint follows, and inverting there
        would ask for gains the model knows least. (Round 2 designed every joint for 1 Hz; a
        lightly damped joint's resonance at 2 Hz was then left to chance.)

    Returns
    -------
    (n_joints, n_w) rad/rad
    """
    if not isinstance(model, JointModels):
        raise TypeError(f"model: expected JointModels, got {type(model).__name__}")
    n_w = as_count("n_w", n_w, minimum=1)
    bands = _bands(model, bandwidth)
    omega, z, freq = _band_grid(model.dt)
    out = np.empty((model.n_joints, n_w))
    for j, (g, n_t) in enumerate(zip(model.g, model.n_t)):
        weight = omega**-4.0 / (1.0 + (freq / bands[j]) ** 4)
        weight /= weight.sum()
        A, b = _design_rows(g, n_t, n_w, z)
        normal = np.real(A.conj().T @ (weight[:, None] * A))
        out[j] = np.linalg.solve(normal + _RIDGE * np.trace(normal) / n_w * np.eye(n_w), np.real(A.conj().T @ (weight * b)))
    return out


def _bands(model: JointModels, bandwidth) -> np.ndarray:
    """(n_joints,) Hz: ``bandwidth`` (a float for every joint, or one per joint) checked, or :func:`model_bandwidth`."""
    if bandwidth is None:
        return model_bandwidth(model)
    bands = as_vector("bandwidth", bandwidth, size=model.n_joints, item="joint")
    if np.any(bands <= 0):
        raise ValueError(f"bandwidth: expected values > 0 Hz, got {bands}")
    return bands


def _band_gram(model: JointModels, n_w: int, bandwidth=None) -> np.ndarray:
    """(n_joints, n_w, n_w): per joint ``Q`` with ``dr' Q dr`` the mean of ``|G(w) dR(w)|²`` over the
    joint's band, the change a coefficient change ``dr`` makes to the model's tracking error
    (``dR(z) = sum_i dr_i (z^(n_t + i) - 1)``), weighted ``1 / (1 + (f / bandwidth)^4)`` on the
    design grid (flat to the band edge, falling with the fourth power beyond). ``bandwidth``
    as :func:`preview_inverse`'s (default: :func:`model_bandwidth`)."""
    bands = _bands(model, bandwidth)
    _, z, freq = _band_grid(model.dt)
    out = np.empty((model.n_joints, n_w, n_w))
    for j, (g, n_t) in enumerate(zip(model.g, model.n_t)):
        weight = 1.0 / (1.0 + (freq / bands[j]) ** 4)
        A = _design_rows(g, n_t, n_w, z)[0]
        out[j] = np.real(A.conj().T @ (weight[:, None] * A)) / weight.sum()
    return out


def _model_error(model: JointModels, ws: list, us: list) -> np.ndarray:
    """(n_joints,): the model's relative error on pairs (path ``w``, commands ``u`` that make the
    robot follow it), at the model period: ``rms(w - predict(u))`` (its mean removed: the bias)
    over ``std(w)``; NaN for a joint that no path moves by ``_AT_REST``. An exact model of a robot
    that followed the paths gives 0 (up to the learning's residual and the noise)."""
    s = model.stride
    err = np.concatenate([np.asarray(w)[::s] - model.predict(np.asarray(u)[::s]) for w, u in zip(ws, us)])
    pos = np.concatenate([np.asarray(w)[::s] for w in ws])
    moving = np.any([np.ptp(np.asarray(w), axis=0) >= _AT_REST for w in ws], axis=0)
    rho = np.sqrt(np.mean((err - err.mean(axis=0)) ** 2, axis=0)) / np.maximum(np.std(pos, axis=0), np.finfo(float).tiny)
    return np.where(moving, rho, np.nan)


def _prior_shape(n_w: int, prior_std: float, gram: np.ndarray | None, spread: float) -> np.ndarray:
    """``L`` (n_w, n_w) with ``L L'`` the prior covariance of ``r_w - r0``: ``prior_std² I`` without
    ``gram``, else the inverse of ``I / prior_std² + gram / spread²`` (eigen-decomposed: ``gram``
    is ill-conditioned, the sum is not)."""
    if gram is None:
        return prior_std * np.eye(n_w)
    precision = np.eye(n_w) / prior_std**2 + gram / max(spread, LS_FLOOR) ** 2
    lam, vec = np.linalg.eigh(precision)
    return vec / np.sqrt(lam)


def _held_path(x: np.ndarray, t: np.ndarray) -> np.ndarray:
    return x[np.clip(t, 0, x.shape[0] - 1)]


def _reversal_offsets(n_t, stride: int, n_r: int) -> tuple[np.ndarray, np.ndarray]:
    """Per joint: the model taps' offsets (n_joints, n_r) ``stride (n_t + 3 - i)``, i = 1..n_r, and the
    command-sample offsets (n_joints, stride (n_r - 1) + 2 stride + 1) their averaging windows cover."""
    nt = np.asarray(n_t, dtype=np.int64)[:, None]
    taps = stride * (nt + _REVERSAL_LEAD + 1 - np.arange(1, n_r + 1))
    dense = stride * (nt + _REVERSAL_LEAD + 1 - n_r) - stride + np.arange(stride * (n_r - 1) + 2 * stride + 1)
    return taps, dense


def _reversal_signs(x: np.ndarray, scale: float) -> np.ndarray:
    """``tanh(scale (x(t + 1) - x(t - 1)))`` (N,) of one joint's path ``x`` (N,), held at both ends."""
    t = np.arange(x.shape[0])
    return np.tanh(scale * (_held_path(x, t + 1) - _held_path(x, t - 1)))


def _reversal_regressors(x: np.ndarray, taps: np.ndarray, stride: int, scale: float, held: bool = False) -> np.ndarray:
    """(N, n_r): the speed sign of ``x`` at ``k + tap``, averaged over ``2 stride + 1`` samples,
    the path held at both ends (beyond them the sign is 0); with ``held`` the held direction of
    motion of :func:`_directions` instead (0 before the start, the last one after the end)."""
    n = x.shape[0]
    lo, hi = int(taps.min()) - stride, int(taps.max()) + stride
    t = np.arange(lo, n + hi)  # every sample a window can reach
    if held:
        signs = np.where(t < 0, 0.0, _directions(np.ascontiguousarray(x, dtype=float)[:, None], scale)[np.clip(t, 0, n - 1), 0])
    else:
        signs = np.tanh(scale * (_held_path(x, t + 1) - _held_path(x, t - 1)))
    k = np.arange(n)[:, None, None] + taps[None, :, None] + np.arange(-stride, stride + 1)[None, None, :]
    return signs[k - lo].mean(axis=2)


def _dense_reversal(coef: np.ndarray, stride: int) -> np.ndarray:
    """The window-averaged taps ``coef`` (n_r,) as coefficients on every command sample of the
    dense offsets of :func:`_reversal_offsets` (newest last)."""
    n_r = coef.size
    dense = np.zeros(stride * (n_r - 1) + 2 * stride + 1)
    width = 2 * stride + 1
    for i, c in enumerate(coef):  # tap i sits at dense position stride (n_r - 1 - i) + stride
        centre = stride * (n_r - 1 - i) + stride
        dense[centre - stride : centre + stride + 1] += c / width
    return dense


class Feedforward:
    """The learned feedforward filter of eq. (4), or eq. (5) with force taps, trained on learned
    commands of one or more paths; optionally with a static term for gears that bend under
    gravity (``static="gravity"``, see the module docstring).

    Parameters
    ----------
    n_w : int
        Number of position coefficients ``r_w1 .. r_wnw`` per joint (the paper uses 7).
    n_f : int
        Number of force coefficients ``r_f1 .. r_fnf`` per joint; 0 (default) gives eq. (4).
    prior_std : float rad/rad
        Prior standard deviation of each ``r_wi`` (they are estimated by the recursive Kalman
        filter; the prior keeps nearly collinear regressors of a smooth path in check).
    force_prior_std : float rad/(N m)
        Prior standard deviation of each ``r_fi``. The default 1e-4 (0.1 mrad per N m of force
        change) is the order of a position servo's transient compliance: 10 to 100 urad per N m
        on the joints of the simulated Manutec r3.
    prior : ``"zero"`` (default, the paper) or ``"model"``
        What the prior of ``r_w`` is centred on: zero, or the model's preview inverse
        (:func:`preview_inverse`, over each joint's own bandwidth), so that directions the
        training paths do not determine (a joint they never move, frequencies they never excite)
        take the model's answer; the model prior also keeps the model's tracking over the band
        within ten times the model's own error on the training paths (see :meth:`fit`).
    n_r : int
        Number of reversal taps per joint (default 0: none, the paper). 19 (with ``prior="model"``,
        ``n_w=11`` and ``direction="held"``) is what ``benchmarks/bench_generalization.py`` chose on
        its validation paths (``pathlearn.reports.demo.OURS``).
    reversal_speed : float rad/s
        ``v_r`` of the reversal taps: planned joint speeds well below it count as a reversal
        (default 0.002, chosen on the validation paths; round 1 used 0.005).
    reversal_prior_std : float rad
        Prior standard deviation of each reversal coefficient (around zero).
    reversal : ``"transient"`` (default) or ``"level"``
        How the reversal taps are fitted. ``"transient"``: their coefficients sum to zero, so a
        joint that keeps its direction gets no reversal correction and the correction of a
        reversal dies out once it is older than the taps reach (a PI speed loop integrates a
        steady friction away). ``"level"`` (round 1): free coefficients, whose sum stays as an
        offset ``sum(r_r) sign(v)`` at every speed; on paths slower than the training path that
        offset made ours worse than eq. (4) (``benchmarks/bench_generalization.py``).
    direction : ``"speed"`` (default) or ``"held"``
        What the reversal taps read. ``"speed"`` (round 2): ``tanh(v / v_r)`` of the planned
        speed, 0 at rest, so that a stop (and a start) is half a reversal. ``"held"``: the joint's
        direction of motion, the sign of its planned speed where that exceeds ``v_r`` and held
        while it is slower (at rest, through a stop), 0 before its first motion: a stop is no
        reversal and a joint that stops and goes on the same way gets no reversal correction;
        one that goes back gets a whole one when it starts again. Where a joint stops, stiction
        holds it wherever the approach left it (the simulated r3), and the learned commands do
        not carry half a reversal's correction there (``benchmarks/bench_generalization.py``).
    static : ``"auto"`` (default), None or ``"none"`` (the paper), or ``"gravity"``
        ``"gravity"`` adds the static term ``Y_j(w(k)) theta_j + b_j`` (module docstring): the
        deflection of elastic gears under gravity, which commands learned from an external
        sensor (a laser tracker, the true link positions) carry and encoder-learned ones do not.
        :meth:`fit` then needs the arm's ``kinematics``. Six-joint arms only. ``"auto"``:
        ``"gravity"`` when :meth:`fit` is given a :class:`~pathlearn.LearnResult` learned from
        a sensor (``learn_path(..., sensor=...)``) as ``u_new``, else ``"none"``; ``static_``
        says which was fitted.
    static_prior_std : float rad
        Prior standard deviation (around zero) of each static coefficient on a common scale: a
        mass column is divided by its largest possible magnitude ``|g| L`` (``L`` the sum of the
        arm's DH link lengths ``sqrt(a² + d²)``), a first moment's by ``|g| L / l`` with
        ``l = L / 6`` (centres of mass taken about a mean link length off their frames'
        origins), and each scaled coefficient, in radians, has this standard deviation; so does
        the offset ``b_j``. One path determines only some combinations of the 24 link
        parameters, and only as well as the learned commands are free of what eq. (4) does not
        model: the prior keeps the rest near zero. The default 7e-5 rad was chosen (with ``l``)
        on the validation paths of :mod:`pathlearn.reports.generalization` with the training
        path learned from the simulated laser tracker, by ``benchmarks/bench_static.py
        --validation`` (mean true error 0.118 mm there; 0.138 at 5e-5, 0.124 at 1e-4, 0.184 at
        2e-4); it is not weak (the simulated r3's coefficients are of order 1e-3 on this
        scale), but many combinations share the deflection between them.

    Attributes (after :meth:`fit`)
    ------------------------------
    r_ : (n_joints, n_w) rad/rad, read-only, the position coefficients ``r_w``
    r_f_ : (n_joints, n_f) rad/(N m), read-only, the force coefficients (no columns for eq. 4)
    n_t_ : tuple of int, dead time of each joint, model samples
    stride_ : int, command samples per model sample
    command_dt_ : float, s, the command period the filter runs at
    noise_std_ : (n_joints,) rad, residual standard deviation of the fit
    r_prior_ : (n_joints, n_w) rad/rad, read-only, the prior mean of ``r_w`` (zeros or the preview inverse)
    r_r_ : (n_joints, n_dense) rad, read-only, the reversal taps on every command sample
        (no columns without reversal taps), at ``reversal_offsets_``
    r_g_ : (n_joints, 24), read-only, the static coefficients ``theta_j`` on the gravity
        regressor's columns (rad kg/(N m) on a mass column, rad kg m/(N m) on a first moment;
        no columns without a static term)
    r_0_ : (n_joints,) rad, read-only, the constant offsets ``b_j`` (zeros without a static term)
    kinematics_ : Kinematics or None, the arm the static term's regressor is computed for
    gravity_ : (3,) m/s², read-only, the gravity of the static term's regressor (world frame)
    static_ : ``"none"`` or ``"gravity"``, the static term fitted (what ``static="auto"`` chose)
    """

    def __init__(
        self,
        n_w: int = 7,
        n_f: int = 0,
        *,
        prior_std: float = 1.0,
        force_prior_std: float = 1e-4,
        prior: str = "zero",
        n_r: int = 0,
        reversal_speed: float = 0.002,
        reversal_prior_std: float = 1e-3,
        reversal: str = "transient",
        static: str | None = "auto",
        static_prior_std: float = 7e-5,
        direction: str = "speed",
    ):
        self.n_w = n_w
        self.n_f = n_f
        self.prior_std = prior_std
        self.force_prior_std = force_prior_std
        self.prior = prior
        self.n_r = n_r
        self.reversal_speed = reversal_speed
        self.reversal_prior_std = reversal_prior_std
        self.reversal = reversal
        self.static = static
        self.static_prior_std = static_prior_std
        self.direction = direction

    @classmethod
    def from_coefficients(
        cls,
        r,
        r_f=None,
        *,
        n_t,
        stride: int = 1,
        command_dt: float,
        noise_std=None,
        prior_std: float = 1.0,
        force_prior_std: float = 1e-4,
        r_r=None,
        reversal_speed: float = 0.002,
        r_prior=None,
        prior: str = "zero",
        reversal_prior_std: float = 1e-3,
        reversal: str = "transient",
        r_g=None,
        r_0=None,
        kinematics: Kinematics | None = None,
        gravity=GRAVITY,
        static_prior_std: float = 7e-5,
        direction: str = "speed",
    ) -> Feedforward:
        """A fitted filter from known coefficients (e.g. ported from elsewhere or written by hand).

        Parameters
        ----------
        r : (n_joints, n_w) rad/rad, position coefficients
        r_f : (n_joints, n_f) rad/(N m), optional, force coefficients (default none: eq. 4)
        n_t : sequence of int, dead time of each joint, model samples
        stride : int, command samples per model sample
        command_dt : float, s
        noise_std : (n_joints,) rad, optional (default 0)
        r_r : (n_joints, stride (n_r + 1) + 1) rad, optional, reversal taps on every command sample
            at the offsets ``reversal_offsets_`` (default none)
        reversal_speed : float rad/s, ``v_r`` of the reversal taps
        r_prior : (n_joints, n_w) rad/rad, optional, the prior mean the coefficients were fitted
            around (default zeros)
        r_g : (6, 24), optional, static coefficients on the gravity regressor's columns (default
            zeros with ``kinematics``); ``r_0`` : (6,) rad, optional, constant offsets (default zeros)
        kinematics : Kinematics, optional
            Gives the filter the static term ``Y_j(w) r_g_j + r_0_j`` (``static="gravity"``);
            required with ``r_g`` or ``r_0``.
        gravity : (3,) m/s², the static term's gravity (world frame; default (0, 0, -9.81))
        prior, reversal_prior_std, reversal, static_prior_std : the hyper-parameters the
            coefficients were fitted with (recorded, not used: the commands depend only on the
            coefficients)
        direction : ``"speed"`` (default) or ``"held"``, what the reversal taps ``r_r`` read
            (see :class:`Feedforward`; used: it changes the commands)
        """
        r = as_table("r", r, rows="joint", columns="tap", n_columns="n_w")
        if r.shape[1] == 0:
            raise ShapeError(f"r: expected an array of shape (n_joints, n_w) with n_w >= 1, got shape {r.shape}")
        n = r.shape[0]
        r_f = np.zeros((n, 0)) if r_f is None else as_table("r_f", r_f, rows="joint", columns="tap", n_rows=n, n_columns="n_f")
        stride = as_count("stride", stride, minimum=1)
        if r_r is not None and np.size(r_r) == 0 and np.shape(r_r)[:1] in ((n,), ()):
            r_r = None  # a saved filter without reversal taps
        r_r = np.zeros((n, 0)) if r_r is None else as_table("r_r", r_r, rows="joint", columns="tap", n_rows=n, n_columns="stride (n_r + 1) + 1")
        n_r = 0
        if r_r.shape[1]:
            n_r, rest = divmod(r_r.shape[1] - 1, stride)
            n_r -= 1
            if rest or n_r < 1:
                raise ShapeError(
                    f"r_r: expected stride (n_r + 1) + 1 columns with n_r >= 1 (stride {stride}: {2 * stride + 1}, {3 * stride + 1}, ...), got {r_r.shape[1]}"
                )
        r_prior = np.zeros_like(r) if r_prior is None else as_table("r_prior", r_prior, rows="joint", columns="tap", n_rows=n, n_columns=r.shape[1])
        if kinematics is None:
            for name, value in (("r_g", r_g), ("r_0", r_0)):
                if value is not None:
                    raise ValueError(
                        f"{name}: a static term needs the kinematics its gravity regressor is computed for: from_coefficients(..., kinematics=...)"
                    )
        else:
            _static_kinematics(kinematics, n)
            n_g = 4 * N_LINKS
            r_g = np.zeros((n, n_g)) if r_g is None else as_table("r_g", r_g, rows="joint", columns="column", n_rows=n, n_columns=str(n_g))
            if r_g.shape[1] != n_g:
                raise ShapeError(f"r_g: expected shape ({n}, {n_g}), one coefficient per column of the gravity regressor, got {r_g.shape}")
            r_0 = np.zeros(n) if r_0 is None else as_vector("r_0", r_0, size=n, item="joint")
        ff = cls(
            n_w=r.shape[1],
            n_f=r_f.shape[1],
            prior_std=prior_std,
            force_prior_std=force_prior_std,
            prior=prior,
            n_r=n_r,
            reversal_speed=reversal_speed,
            reversal_prior_std=reversal_prior_std,
            reversal=reversal,
            static=None if kinematics is None else "gravity",
            static_prior_std=static_prior_std,
            direction=direction,
        )
        static = None if kinematics is None else (r_g, r_0, kinematics, gravity)
        ff._set_learned(r, r_f, n_t, stride, command_dt, np.zeros(n) if noise_std is None else noise_std, r_r=r_r, r_prior=r_prior, static=static)
        return ff

    def _set_learned(self, r, r_f, n_t, stride, command_dt, noise_std, *, r_r=None, r_prior=None, static=None):
        """Store the learned attributes; ``static`` is (r_g, r_0, kinematics, gravity) or None."""
        n = r.shape[0]
        n_t = tuple(as_count(f"n_t[{j}]", v) for j, v in enumerate(n_t))
        if len(n_t) != n:
            raise ShapeError(f"n_t: expected {n} dead times (one per row of r), got {len(n_t)}")
        if self.prior not in PRIORS:
            raise ValueError(f"prior: expected one of {PRIORS}, got {self.prior!r}")
        if self.reversal not in REVERSALS:
            raise ValueError(f"reversal: expected one of {REVERSALS}, got {self.reversal!r}")
        if self.direction not in DIRECTIONS:
            raise ValueError(f"direction: expected one of {DIRECTIONS}, got {self.direction!r}")
        self.r_ = readonly(as_table("r", r, rows="joint", columns="tap"))
        self.r_f_ = readonly(as_table("r_f", r_f, rows="joint", columns="tap"))
        self.r_r_ = readonly(np.zeros((n, 0)) if r_r is None else as_table("r_r", r_r, rows="joint", columns="tap"))
        self.r_prior_ = readonly(np.zeros_like(self.r_) if r_prior is None else as_table("r_prior", r_prior, rows="joint", columns="tap"))
        self.n_t_ = n_t
        self.stride_ = as_count("stride", stride, minimum=1)
        self.command_dt_ = check_dt("command_dt", command_dt)
        self.noise_std_ = readonly(as_vector("noise_std", noise_std, size=n, item="joint"))
        if self.r_r_.shape[1]:
            as_positive("reversal_speed", self.reversal_speed)
        if static is None:
            self.r_g_, self.r_0_, self.kinematics_ = readonly(np.zeros((n, 0))), readonly(np.zeros(n)), None
            self.gravity_ = readonly(np.array(GRAVITY))
        else:
            r_g, r_0, kinematics, gravity = static
            self.r_g_ = readonly(as_table("r_g", r_g, rows="joint", columns="column"))
            self.r_0_ = readonly(as_vector("r_0", r_0, size=n, item="joint"))
            self.kinematics_ = _static_kinematics(kinematics, n)
            self.gravity_ = readonly(as_vector("gravity", gravity, size=3))
        self.static_ = "none" if self.kinematics_ is None else "gravity"

    def _static(self):
        """(kinematics, r_g, r_0, gravity) of :func:`~pathlearn.kinematics.gravity.static_term`, or None."""
        if self.kinematics_ is None:
            return None
        return self.kinematics_, self.r_g_, self.r_0_, self.gravity_

    def _check_fitted(self):
        if not hasattr(self, "r_"):
            raise NotFittedError("this Feedforward is not fitted yet: call fit(w, u_new, model=...) or Feedforward.load(path)")

    @staticmethod
    def _offsets(n_t, stride: int, n_taps: int) -> np.ndarray:
        return stride * (np.asarray(n_t)[:, None] + np.arange(1, n_taps + 1))

    @property
    def offsets_(self) -> np.ndarray:
        """(n_joints, max(n_w, n_f)) int, lookahead of tap ``i`` in command samples,
        ``stride (n_t + i)``, shared by the position and the force coefficient ``i``."""
        self._check_fitted()
        return self._offsets(self.n_t_, self.stride_, max(self.r_.shape[1], self.r_f_.shape[1]))

    @property
    def reversal_offsets_(self) -> np.ndarray:
        """(n_joints, n_dense) int, offsets in command samples of the reversal taps ``r_r_``
        (no columns without them): ``stride (n_t + 3 - n_r) - stride`` .. ``stride (n_t + 3) - 1``."""
        self._check_fitted()
        n_r = self.r_r_.shape[1] and (self.r_r_.shape[1] - 1) // self.stride_ - 1
        if n_r == 0:
            return np.zeros((self.r_.shape[0], 0), dtype=np.int64)
        return _reversal_offsets(self.n_t_, self.stride_, n_r)[1]

    @property
    def lookahead_(self) -> int:
        """Command samples of future path the filter needs: ``stride (max n_t + max(n_w, n_f))``,
        or with reversal taps ``stride (max n_t + 3)`` if that is more."""
        return _lookahead(self.offsets_, self.reversal_offsets_)

    def _reversal(self):
        """(r_r, offsets, 1 / (2 command_dt v_r), held): the reversal taps as the kernel takes them,
        ``held`` True when they read held directions of motion (``direction="held"``)."""
        scale = 1.0 / (2.0 * self.command_dt_ * float(self.reversal_speed)) if self.r_r_.shape[1] else 0.0
        return self.r_r_, self.reversal_offsets_, scale, self.direction == "held" and self.r_r_.shape[1] > 0

    def fit(self, w, u_new, *, model: JointModels, forces=None, current=None, prior_runs=None, kinematics=None, deflection=None) -> Feedforward:
        """Estimate ``r_w`` (and ``r_f``) per joint from desired paths and the commands learned for them.

        Parameters
        ----------
        w : (N, n_joints) rad, or a list of such arrays (one per path)
            Desired positions at the robot's command period ``model.command_dt``.
        u_new : like ``w``, or LearnResult (or a list of them)
            The learned commands for each path (e.g. ``learn_path(...).commands``, or the
            :class:`~pathlearn.LearnResult` itself: its best commands, and with ``static="auto"``
            the static term when it was learned from a sensor).
        model : JointModels
            Gives each joint's dead time and the stride ``model.dt / model.command_dt``.
        forces : like ``w``, N m; required with ``n_f > 0``, refused with ``n_f = 0``
            Predicted joint-space contact forces ``f_hat`` of each path
            (:func:`pathlearn.contact.predicted_joint_forces`).
        current : like ``w``, N m, optional
            The current forces ``f(k)`` of eq. (5); default ``forces`` (the prediction).
        prior_runs : Run or list of Run, optional
            Executed runs (e.g. the identification run of :func:`pathlearn.training_motion`, which
            moves every joint) for the joints that no path moves (by less than 1 mrad): their
            coefficients (position and reversal taps) are fitted to the runs' pairs
            (``run.measured``, ``run.command``), the commands that made the robot follow what was
            measured, around the prior, instead of being the prior alone. Joints the paths move
            are fitted as without. At ``model.command_dt``; not with force taps (the runs carry
            no forces).
        kinematics : Kinematics; required with ``static="gravity"``, refused without
            The arm whose gravity regressor the static term uses (e.g. ``robot.kinematics``),
            evaluated at the planned positions ``w`` (and at the runs' measured positions for
            ``prior_runs``). The fitted filter keeps it: :meth:`apply`, :meth:`stream` and
            :meth:`save` need nothing more.
        deflection : pathlearn.sensing.StaticDeflection or a list of them, optional
            A static calibration (:func:`pathlearn.sensing.static_deflection`: the deflection
            an external sensor saw at rest over the workspace). The static term's coefficients
            are first estimated from it (all joints at once, through the Jacobian, around the
            ``static_prior_std`` prior), and that estimate, mean and covariance, is their prior
            in the fit to the paths: the term then holds where the calibration's poses were,
            not only near the training paths. Needs the static term (with ``static="auto"``,
            giving it turns the term on).

        Returns
        -------
        self

        The prior of ``r_w`` is ``N(r0, prior_std² I)`` around ``r0 = 0`` (``prior="zero"``, the
        paper) or the preview inverse (``prior="model"``). With the model prior, its precision also
        holds ``d = r_w - r0`` to the model's tracking over the joint's band: ``d' Q d / s²`` with
        ``d' Q d`` the mean of ``|G(w) dR(w)|²`` over the band (flat to the joint's -3 dB
        frequency, falling with the fourth power beyond) and ``s`` ten times the model's relative
        error on the pairs fitted (``rms(w - model.predict(u_new))`` over ``std(w)``, at the model
        period): a training path the model explains to 0.03 % (the benchmark's linear plants) may
        move the model's tracking by 0.3 %, one it explains to 0.5 % (the r3's friction and gears)
        by 5 %.
        A correction the path asks for at its own frequencies is then made by the coefficient
        change that least disturbs the others: a sine of 0.3 Hz no longer re-tunes the filter for
        0.3 Hz at the cost of the joint's resonance at 2 Hz
        (``benchmarks/bench_generalization.py --only plant``).

        Joints that do not move in any path (and, with ``prior_runs``, in any run) get the prior
        mean: ``r_w = 0`` with ``prior="zero"`` (commands equal to the path); force
        regressors that vanish (to rounding) on a joint leave its ``r_f`` at 0, so zero forces
        give exactly the coefficients of eq. (4). Static regressor columns that vanish on a
        joint (those of the links before it; every one of a joint turning about the vertical)
        leave their coefficients at 0. With ``static=None`` the coefficients are those of a
        filter without the option, to the bit.
        """
        n_w = as_count("n_w", self.n_w, minimum=1)
        n_f = as_count("n_f", self.n_f)
        prior_std = as_positive("prior_std", self.prior_std)
        force_prior_std = as_positive("force_prior_std", self.force_prior_std)
        if self.prior not in PRIORS:
            raise ValueError(f"prior: expected one of {PRIORS}, got {self.prior!r}")
        n_r = as_count("n_r", self.n_r)
        reversal_speed = as_positive("reversal_speed", self.reversal_speed)
        reversal_prior_std = as_positive("reversal_prior_std", self.reversal_prior_std)
        if self.reversal not in REVERSALS:
            raise ValueError(f"reversal: expected one of {REVERSALS}, got {self.reversal!r}")
        transient = self.reversal == "transient"
        if self.direction not in DIRECTIONS:
            raise ValueError(f"direction: expected one of {DIRECTIONS}, got {self.direction!r}")
        held = self.direction == "held"
        if transient and n_r == 1:
            raise ValueError("n_r: the transient reversal taps need n_r >= 2 (their coefficients sum to zero), got 1")
        n_rev = n_r - 1 if transient and n_r else n_r  # free reversal coefficients
        u_new, sensed = _learned_commands(u_new)
        static = _static_kind(self.static, sensed=sensed or deflection is not None) == "gravity"
        static_prior_std = as_positive("static_prior_std", self.static_prior_std)
        if not isinstance(model, JointModels):
            raise TypeError(f"model: expected JointModels, got {type(model).__name__}")
        if static and kinematics is None:
            why = (
                "the commands were learned from a sensor, so static='auto' fits the static term, which needs"
                if self.static == "auto"
                else "static='gravity' needs"
            )
            raise ValueError(
                f"kinematics: {why} the arm's kinematics for its gravity regressor: fit(..., kinematics=robot.kinematics), or Feedforward(static='none')"
            )
        if not static and kinematics is not None and self.static != "auto":
            raise ValueError(f"kinematics: this Feedforward has no static term (static={self.static!r}), so it takes no kinematics; set static='gravity'")
        if not static and deflection is not None:
            raise ValueError(
                f"deflection: a static calibration is for the static term, which this Feedforward has not (static={self.static!r}); set static='gravity'"
            )
        if not static:
            kinematics = None
        calibration = None  # the static coefficients' prior from a calibration: mean, covariance, columns seen
        if static:
            kinematics = _static_kinematics(kinematics, model.n_joints)
            column_scale = _static_scale(kinematics, np.asarray(GRAVITY))
            if deflection is not None:
                calibration = _calibrated_prior(_as_deflections(deflection, model.n_joints), kinematics, column_scale, static_prior_std)
        ws, us = _as_paths(w), _as_paths(u_new)
        if len(ws) != len(us) or not ws:
            raise ShapeError(f"u_new: expected {len(ws)} paths like w, got {len(us)}")
        for name, series in (("w", ws), ("u_new", us)):
            for p, x in enumerate(series):
                check_period(f"{name}[{p}]" if len(series) > 1 else name, x, model.command_dt, owner="model.command_dt")
        n = model.n_joints
        ws = [as_signal(f"w[{p}]", x, n_joints=n, min_samples=2) for p, x in enumerate(ws)]
        us = [as_signal(f"u_new[{p}]", x, n_joints=n) for p, x in enumerate(us)]
        for p, (x, y) in enumerate(zip(ws, us)):
            if x.shape != y.shape:
                raise ShapeError(f"u_new[{p}]: expected shape {x.shape} like w[{p}], got {y.shape}")
        fs, cs = self._path_forces(n_f, ws, forces, current)
        offsets = self._offsets(model.n_t, model.stride, max(n_w, n_f))
        scale = max((float(np.abs(f).max()) for f in fs), default=0.0)
        prior_var = np.concatenate([np.full(n_w, prior_std**2), np.full(n_f, force_prior_std**2)])
        taps = _reversal_offsets(model.n_t, model.stride, n_r)[0]
        rscale = 1.0 / (2.0 * model.command_dt * reversal_speed)

        gram = _band_gram(model, n_w) if self.prior == "model" else None

        def static_regressors(ws):
            """Per path the gravity regressor (N, n_joints, 24) of its positions, each column
            divided by its largest possible magnitude; none without a static term."""
            return [gravity_regressor(kinematics, x) / column_scale for x in ws] if static else []

        def solve(ws, us, fs, cs, r0, c0, ys):
            """Per joint, ``r_w`` around ``r0``, ``r_f`` around 0, the reversal taps ``c``
            (n_joints, n_r) around ``c0`` and the static coefficients (on the scaled regressors
            ``ys``, and the offset) around 0 fitted to the pairs ``(ws, us)``; and the noise."""
            r, r_f, c, noise = np.empty((n, n_w)), np.zeros((n, n_f)), np.zeros((n, n_r)), np.empty(n)
            r_g, r_0 = np.zeros((n, 4 * N_LINKS)), np.zeros(n)
            spread = _MODEL_ERROR_FACTOR * _model_error(model, ws, us) if gram is not None else np.full(n, np.nan)
            for j in range(n):
                phi = np.concatenate([_regressors(x[:, j], x[:, j], offsets[j, :n_w]) for x in ws])
                # r_w - r0 = shape @ eta, eta ~ N(0, I): the prior precision of r_w is I / prior_std² plus,
                # with the model prior, the band's tracking change over (factor x the model's error)²
                shape = _prior_shape(n_w, prior_std, gram[j] if gram is not None and np.isfinite(spread[j]) else None, spread[j])
                if n_f:
                    phi_f = np.concatenate([_regressors(f[:, j], g[:, j], offsets[j, :n_f]) for f, g in zip(fs, cs)])
                    informative = np.abs(phi_f).max(axis=0) > _NEGLIGIBLE_FORCE * scale
                    phi = np.hstack([phi, phi_f[:, informative]])
                    keep = np.concatenate([np.ones(n_w, dtype=bool), informative])
                else:
                    keep = np.ones(n_w, dtype=bool)
                variances = prior_var[keep].copy()
                variances[:n_w] = 1.0
                centre = r0[j]
                if n_r:
                    rev = np.concatenate([_reversal_regressors(x[:, j], taps[j], model.stride, rscale, held) for x in ws])
                    if transient:  # c_nr = -(c_1 + ... + c_nr-1): regressors relative to the oldest tap
                        rev = rev[:, :-1] - rev[:, -1:]
                    phi = np.hstack([phi, rev])
                    variances = np.concatenate([variances, np.full(n_rev, reversal_prior_std**2)])
                n_s = 0  # static columns kept, and the offset
                if static:
                    y_j = np.concatenate([y[:, j, :] for y in ys])
                    kept = np.abs(y_j).max(axis=0, initial=0.0) > _NEGLIGIBLE_STATIC
                    if calibration is not None:  # and the columns the calibration saw
                        kept |= calibration[2][j]
                    phi_s = np.hstack([y_j[:, kept], np.ones((y_j.shape[0], 1))])
                    n_s = int(kept.sum()) + 1
                    s_centre, s_shape = np.zeros(n_s), static_prior_std * np.eye(n_s)
                    if calibration is not None:  # around the calibration's estimate, in the shape of its covariance
                        block = np.append(kept, True)
                        s_centre, s_shape = calibration[0][j, block], _cov_shape(calibration[1][j][np.ix_(block, block)])
                    offset_s = phi_s @ s_centre
                    phi = np.hstack([phi, phi_s @ s_shape])
                    variances = np.concatenate([variances, np.ones(n_s)])
                # the prior is centred on (r0, c0, the static centre): estimate the difference from it
                target = np.concatenate([y[:, j] - x[:, j] for x, y in zip(ws, us)]) - phi[:, :n_w] @ centre
                if static:
                    target -= offset_s
                phi[:, :n_w] = phi[:, :n_w] @ shape
                if n_r:
                    target -= rev @ c0[j, :n_rev]
                theta, noise[j] = estimate(phi, target, prior_var=variances, memory=np.full(phi.shape[1], _MEMORY * target.size))
                r[j] = centre + shape @ theta[:n_w]
                n_fk = int(keep[n_w:].sum())
                r_f[j, keep[n_w:]] = theta[n_w : n_w + n_fk]
                if n_r:
                    free = c0[j, :n_rev] + theta[n_w + n_fk : n_w + n_fk + n_rev]
                    c[j] = np.append(free, -free.sum()) if transient else free
                if static:
                    coef = s_centre + s_shape @ theta[phi.shape[1] - n_s :]
                    r_g[j, kept] = coef[:-1] / column_scale[kept]
                    r_0[j] = coef[-1]
            return r, r_f, c, noise, r_g, r_0

        r0 = preview_inverse(model, n_w) if self.prior == "model" else np.zeros((n, n_w))
        c0 = np.zeros((n, n_r))
        if prior_runs is not None:  # the runs' fit is the prior of the joints the paths leave at rest
            pw, pu = self._prior_pairs(prior_runs, model)
            rest = np.all([np.ptp(x, axis=0) < _AT_REST for x in ws], axis=0)
            r_runs, _, c_runs, *_ = solve(pw, pu, [], [], r0, c0, static_regressors(pw))
            r0, c0 = np.where(rest[:, None], r_runs, r0), np.where(rest[:, None], c_runs, c0)
        r, r_f, c, noise, r_g, r_0 = solve(ws, us, fs, cs, r0, c0, static_regressors(ws))
        r_r = np.array([_dense_reversal(row, model.stride) for row in c]) if n_r else np.zeros((n, 0))
        learned_static = (r_g, r_0, kinematics, GRAVITY) if static else None
        self._set_learned(r, r_f, model.n_t, model.stride, model.command_dt, noise, r_r=r_r, r_prior=r0, static=learned_static)
        return self

    def _prior_pairs(self, prior_runs, model) -> tuple[list, list]:
        """Validated (measured, command) pairs of ``prior_runs``."""
        if self.n_f:
            raise ValueError(f"prior_runs: not with force taps (n_f = {self.n_f}): the runs carry no forces")
        runs = _as_paths(prior_runs)
        if not runs:
            raise ValueError("prior_runs: expected a Run or a non-empty list of Runs, got an empty list")
        ws, us = [], []
        for p, run in enumerate(runs):
            name = f"prior_runs[{p}]" if len(runs) > 1 else "prior_runs"
            if not (hasattr(run, "measured") and hasattr(run, "command") and hasattr(run, "dt")):
                raise TypeError(f"{name}: expected a Run (measured, command, dt), got {type(run).__name__}")
            if abs(float(run.dt) - model.command_dt) > 1e-9 * model.command_dt:
                raise PeriodError(f"{name}: the run's dt {float(run.dt)} s differs from model.command_dt {model.command_dt} s")
            x = as_signal(f"{name}.measured", np.asarray(run.measured), n_joints=model.n_joints, min_samples=2)
            y = as_signal(f"{name}.command", np.asarray(run.command), n_joints=model.n_joints)
            if x.shape != y.shape:
                raise ShapeError(f"{name}.command: expected shape {x.shape} like {name}.measured, got {y.shape}")
            ws.append(x)
            us.append(y)
        return ws, us

    @staticmethod
    def _path_forces(n_f: int, ws: list, forces, current, *, one_path: bool = False) -> tuple[list, list]:
        """Validated per-path predicted and current forces (lists like ``ws``), empty for ``n_f = 0``.
        ``one_path``: ``ws`` is the single path ``w`` of :meth:`apply` (errors say ``forces``, not ``forces[0]``)."""
        if n_f == 0:
            for name, value in (("forces", forces), ("current", current)):
                if value is not None:
                    raise ValueError(f"{name}: this Feedforward has no force taps (n_f = 0), so it takes no forces; set n_f > 0 for eq. (5)")
            return [], []
        if forces is None:
            what = "along w" if one_path else "of each path"
            raise ValueError(f"forces: expected the predicted joint forces (N, n_joints) N m {what} for the n_f = {n_f} force taps, got None")
        out = []
        for name, value in (("forces", forces), ("current", forces if current is None else current)):
            items = [value] if one_path else _as_paths(value)
            if len(items) != len(ws):
                raise ShapeError(f"{name}: expected {len(ws)} paths like w, got {len(items)}")
            checked = []
            for p, (x, item) in enumerate(zip(ws, items)):
                arg, like = (name, "w") if one_path else (f"{name}[{p}]", f"w[{p}]")
                y = as_signal(arg, item, n_joints=x.shape[1])
                if x.shape != y.shape:
                    raise ShapeError(f"{arg}: expected shape {x.shape} like {like}, got {y.shape}")
                checked.append(y)
            out.append(checked)
        return out[0], out[1]

    def apply(self, w, forces=None, *, current=None) -> np.ndarray:
        """Commands (N, n_joints) rad for a whole planned path ``w`` (N, n_joints) rad at ``command_dt_``,
        returned as a :class:`~pathlearn.TimeSeries` at ``command_dt_`` (a ``w`` carrying another
        period is a :class:`~pathlearn.PeriodError`).

        ``forces`` (N, n_joints) N m, the predicted joint forces along the path, are required with
        force taps and refused without; ``current`` (N, n_joints) N m optionally replaces the
        current force ``f(k)`` (default: ``forces``). A static term is computed from ``w`` with
        the kinematics the filter was fitted with.
        """
        self._check_fitted()
        check_period("w", w, self.command_dt_, owner="the filter's command_dt_")
        w = as_signal("w", w, n_joints=self.r_.shape[0])
        fs, cs = self._path_forces(self.r_f_.shape[1], [w], forces, current, one_path=True)
        f, c = (fs[0], cs[0]) if fs else (np.zeros_like(w), np.zeros_like(w))
        static = self._static()
        s = np.zeros((w.shape[0], 0)) if static is None else static_term(static[0], w, *static[1:])
        r_r, r_offsets, r_scale, held = self._reversal()
        return TimeSeries(_apply(w, f, c, self.r_, self.r_f_, self.offsets_, r_r, r_offsets, r_scale, s, held), self.command_dt_)

    def stream(self) -> FeedforwardStream:
        """A fresh online filter (see :class:`FeedforwardStream`)."""
        self._check_fitted()
        return FeedforwardStream(self.r_, self.r_f_, self.offsets_, self.command_dt_, self._reversal(), self._static())

    def save(self, path) -> Path:
        """Write the fitted filter to ``path`` (``.npz`` appended if missing): coefficients plus JSON
        metadata (format version, units, periods, dead times, hyper-parameters). With a static
        term the file also holds the kinematics' DH table, base, tool and the gravity, so that the
        loaded filter computes the same commands on its own (joint ranges are not kept)."""
        self._check_fitted()
        meta = {
            "format": "pathlearn.Feedforward",
            "format_version": FORMAT_VERSION,
            "units": {
                "r": "rad/rad",
                "r_f": "rad/(N m)",
                "r_r": "rad",
                "r_prior": "rad/rad",
                "reversal_speed": "rad/s",
                "command_dt": "s",
                "noise_std": "rad",
                "n_t": "model samples",
                "r_g": "rad kg/(N m) (mass columns), rad kg m/(N m) (first moments)",
                "r_0": "rad",
                "static_prior_std": "rad",
                "static_dh": "m (d, a), rad (alpha, theta_offset)",
                "static_base": "m (translation)",
                "static_tool_offset": "m",
                "gravity": "m/s^2",
            },
            "n_w": self.r_.shape[1],
            "n_f": self.r_f_.shape[1],
            "prior_std": float(self.prior_std),
            "force_prior_std": float(self.force_prior_std),
            "n_t": list(self.n_t_),
            "stride": self.stride_,
            "command_dt": self.command_dt_,
            "prior": self.prior,
            "n_r": self.n_r,
            "reversal_speed": float(self.reversal_speed),
            "reversal_prior_std": float(self.reversal_prior_std),
            "reversal": self.reversal,
            "direction": self.direction,
            "static": "none" if self.kinematics_ is None else "gravity",
            "static_prior_std": float(self.static_prior_std),
        }
        arrays = {"r": self.r_, "r_f": self.r_f_, "noise_std": self.noise_std_, "r_r": self.r_r_, "r_prior": self.r_prior_}
        kin = self.kinematics_
        if kin is not None:  # rows d, a, alpha, theta_offset
            arrays.update(
                r_g=self.r_g_,
                r_0=self.r_0_,
                gravity=self.gravity_,
                static_dh=np.stack([kin.d, kin.a, kin.alpha, kin.theta_offset]),
                static_base=kin.base,
                static_tool_offset=kin.tool_offset,
                static_tool_rotation=kin.tool_rotation,
            )
        return _npzfile.write(path, meta, arrays)

    @classmethod
    def load(cls, path) -> Feedforward:
        """Read a filter written by :meth:`save` (format version 4, or 3: no static term, or 2: no
        reversal taps either, or 1: eq. 4); the round trip is exact.
        ``path`` is read as given when it is a file, else with ``.npz`` appended.

        Raises ``FileNotFoundError`` for a missing file and :class:`~pathlearn.FormatError`
        (naming the file) for anything wrong in it.
        """
        path, meta, data = _npzfile.read(path, "pathlearn.Feedforward", (1, 2, 3, FORMAT_VERSION))
        with _npzfile.reading(path):
            r_f = data.get("r_f")
            static = meta.get("static", "none")
            if static not in STATICS:
                raise ValueError(f"static: expected one of {STATICS}, got {static!r}")
            kinematics, extra = None, {}
            if static == "gravity":
                dh = data["static_dh"]
                if np.shape(dh) != (4, 6):
                    raise ValueError(f"static_dh: expected shape (4, 6) (rows d, a, alpha, theta_offset), got {np.shape(dh)}")
                kinematics = Kinematics(
                    d=dh[0],
                    a=dh[1],
                    alpha=dh[2],
                    theta_offset=dh[3],
                    base=data["static_base"],
                    tool_offset=data["static_tool_offset"],
                    tool_rotation=data["static_tool_rotation"],
                )
                extra = {"r_g": data["r_g"], "r_0": data["r_0"], "gravity": data["gravity"]}
            return cls.from_coefficients(
                data["r"],
                r_f,
                n_t=meta["n_t"],
                stride=meta["stride"],
                command_dt=meta["command_dt"],
                noise_std=data["noise_std"],
                prior_std=meta["prior_std"],
                force_prior_std=meta.get("force_prior_std", 1e-4),
                r_r=data.get("r_r"),
                reversal_speed=meta.get("reversal_speed", 0.005),
                r_prior=data.get("r_prior"),
                prior=meta.get("prior", "zero"),
                reversal_prior_std=meta.get("reversal_prior_std", 1e-3),
                reversal=meta.get("reversal", "level"),  # round 1's version-3 files: free taps
                direction=meta.get("direction", "speed"),  # files before held directions
                kinematics=kinematics,
                static_prior_std=meta.get("static_prior_std", 7e-5),
                **extra,
            )
