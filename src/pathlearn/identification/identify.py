"""Identification of the coarse per-joint model of eq. (1) (sect. 2.1 of the paper)."""

from __future__ import annotations

import warnings

import numpy as np
from scipy import linalg

from .._validation import as_count, as_signal, as_stride, carried_period, check_dt, check_period
from ..errors import ExcitationError, ShapeError
from ..estimation import LS_FLOOR, estimate
from .model import JointModels, Selection
from .refine import _lags

__all__ = ["identify", "MAX_CONDITION", "MAX_STRIDE", "PERIOD_TAPS"]

#: Largest condition number of the (unit-column) matrix of the first ``_CONDITION_LAGS`` command
#: lags that counts as excited. The default training motion (a 0.05 rad sweep with 0.5 mrad
#: excitation) gives about 2e4 over 20 lags; the same sweep without excitation gives more than 1e12.
MAX_CONDITION = 1e6
#: Command lags (model samples) over which the excitation's condition number is checked.
_CONDITION_LAGS = 20
#: Prior standard deviation of every tap (rad/rad): weak, the data decide.
_TAP_PRIOR_STD = 10.0
#: Random-walk memories, in multiples of the number of equations: the bias drifts by about its
#: standard error over the record, the taps by a hundredth of theirs.
_BIAS_MEMORY, _TAP_MEMORY = 1.0, 100.0
#: Longest model period the default search tries, in command periods (the paper: 2, 16 ms from
#: 8 ms commands).
MAX_STRIDE = 4
#: Taps an impulse response may need at the default period: the shortest period at which every
#: joint's chosen n_g is at most this (the learning's cost grows as n_g²; the paper's r3 needs 9-14
#: at 16 ms, more than 20 at 8 ms).
PERIOD_TAPS = 20
#: Smallest share of the measured motion's variance (about its mean) that the chosen model must
#: explain; below it the measurements do not answer the commands (wrong data, wrong joints).
MIN_EXPLAINED = 0.5


def _candidates(name: str, given, maximum: int, minimum: int) -> tuple[int, ...]:
    if given is not None:
        return (as_count(name, given, minimum=minimum),)
    return tuple(range(minimum, as_count(f"max_{name}", maximum, minimum=minimum) + 1))


def _fit_joint(u: np.ndarray, y: np.ndarray, n_t_cands, n_g_cands, joint: int):
    """Select the order by BIC, then estimate with the Kalman filter. Returns (n_t, g, g0, sigma, Selection).

    Every sample is an equation, the commands before the first held at the first (the run starts
    at rest, as :meth:`JointModels.predict` and the learning take it), so that every candidate is
    fitted to the same targets however long its window."""
    u_mean, y_mean = u.mean(), y.mean()
    uc, yc = u - u_mean, y - y_mean
    if np.ptp(u) == 0:
        raise ExcitationError(f"u: joint {joint} is commanded a constant {u_mean:.6g} rad: excitation is missing")
    if np.ptp(y) == 0:
        raise ExcitationError(f"y: joint {joint} never moved (constant measurement {y_mean:.6g} rad): excitation is missing")
    top = max(n_g_cands)
    lags = _lags(uc, max(n_t_cands) + top)
    target = yc
    n_eq = target.size

    width = min(top, _CONDITION_LAGS)
    window = lags[width:, :width]  # the commands' own lags, none held before the start
    sv = np.linalg.svd(window / np.linalg.norm(window, axis=0), compute_uv=False)
    condition = float(sv[0] / sv[-1]) if sv[-1] > 0 else np.inf
    if condition > MAX_CONDITION:
        raise ExcitationError(
            f"u: joint {joint}: excitation is missing: the first {window.shape[1]} command lags of the model are nearly "
            f"collinear (condition number {condition:.3g} > {MAX_CONDITION:.0g}); superpose stochastic excitation "
            f"on the motion (see pathlearn.training_motion) or search smaller n_g"
        )

    rss_floor = n_eq * (LS_FLOOR * np.sqrt(np.mean(target**2))) ** 2
    criterion = np.empty((len(n_t_cands), len(n_g_cands)))
    rss_of = np.empty_like(criterion)
    sizes = np.array(n_g_cands)
    for a, n_t in enumerate(n_t_cands):
        # the models of one dead time are nested in n_g: the triangular factor of [bias, the top's
        # lags, target] gives each one's residual, the target's part beyond its first k columns
        # (|R[k:, -1]|², k = 1 + n_g), without forming the orthogonal factor
        factor = linalg.qr(np.concatenate([np.ones((n_eq, 1)), lags[:, n_t : n_t + top], target[:, None]], axis=1), mode="r", check_finite=False)[0]
        tail = factor[:, -1]
        beyond = np.cumsum((tail**2)[::-1])[::-1]  # beyond[k]: energy of the target outside the first k columns
        rss = rss_of[a] = beyond[1 + sizes]
        criterion[a] = n_eq * np.log(np.maximum(rss, rss_floor) / n_eq) + (sizes + 1) * np.log(n_eq)
    selection = Selection(n_t_cands, n_g_cands, criterion, n_eq, condition)
    n_t, n_g = selection.chosen
    explained = 1.0 - rss_of[n_t_cands.index(n_t), n_g_cands.index(n_g)] / float(target @ target)
    if explained < MIN_EXPLAINED:
        raise ExcitationError(
            f"y: joint {joint}: the commands explain only {100 * max(explained, 0.0):.0f} % of the measured motion "
            f"(expected at least {100 * MIN_EXPLAINED:.0f} %): the measurements do not answer these commands "
            f"(another joint, another run, or no motion above the noise)"
        )

    regressors = np.concatenate([np.ones((n_eq, 1)), lags[:, n_t : n_t + n_g]], axis=1)
    prior_var = np.r_[100.0 * np.mean(target**2), np.full(n_g, _TAP_PRIOR_STD**2)]
    memory = n_eq * np.r_[_BIAS_MEMORY, np.full(n_g, _TAP_MEMORY)]
    theta, sigma = estimate(regressors, target, prior_var=prior_var, memory=memory)
    g = theta[1:]
    g0 = theta[0] + y_mean - g.sum() * u_mean
    return n_t, g, g0, sigma, selection


def identify(u, y, *, dt=None, period=None, n_g=None, n_t=None, max_n_t=10, max_n_g=None) -> JointModels:
    """Identify per joint the dead time, impulse response and bias of eq. (1).

    ``y(k + n_t + 1) = g0 + sum_{i=1}^{n_g} g_i u(k - i + 1)`` is estimated with the recursive
    Kalman filter of :mod:`pathlearn.estimation` (parameters as slow random walks, the
    bias ``g0`` faster; the measurement noise is the residual level of a least-squares pass).
    Orders not given are chosen per joint by the Bayesian information criterion over all
    ``0 <= n_t <= max_n_t`` and ``1 <= n_g <= max_n_g``, every candidate fitted to the same
    targets: every sample, the commands before the first taken equal to it (the run starts at
    rest, as every executed :class:`~pathlearn.Run` does and as :meth:`JointModels.predict` and
    the learning assume); ``model.selection[j]`` records the search.

    Parameters
    ----------
    u : (n_samples, n_joints) rad
        Commands sent, one row every ``dt`` (e.g. :func:`training_motion` executed).
    y : (n_samples, n_joints) rad
        Measured joint positions at the same instants.
    dt : float, s, optional
        Sample period of ``u`` and ``y`` (the robot's command period). Default: the period that
        ``u`` carries (e.g. ``run.command``, a :class:`~pathlearn.TimeSeries`); ``u`` and ``y``
        carrying another period than ``dt`` is a :class:`~pathlearn.PeriodError`.
    period : float, s, optional
        The model's period, a multiple of ``dt``; ``u`` and ``y`` are both decimated to it (the
        paper identifies at 16 ms from 8 ms commands). Default: the shortest of ``dt``,
        ``2 dt`` .. ``MAX_STRIDE · dt`` (4) at which every joint's impulse response fits in
        ``PERIOD_TAPS`` (20) taps below the top of its search (on the demo's 8 ms robot: 16 ms),
        as long as the samples suffice, else the longest; ``dt`` when ``n_g`` is given.
    n_g, n_t : int, optional
        Fix the number of taps (>= 1) or the dead time (>= 0, samples of ``period``) of every joint.
    max_n_t : int
        Upper end of the ``n_t`` search when ``n_t`` is not given.
    max_n_g : int, optional
        Upper end of the ``n_g`` search when ``n_g`` is not given. Default: what the samples
        support, ``n_t + n_g`` up to half the samples at the model period (every tap then seen
        in at least half the equations); a lightly damped joint may need a hundred taps.

    Returns
    -------
    JointModels
        With ``noise_std`` the residual standard deviation of each joint's fit, rad. A
        ``UserWarning`` says which joints chose the largest ``n_g`` or ``n_t`` searched at the
        chosen period (a truncated impulse response makes learning slowly diverge, see the
        paper's section 2.1; a dead time at the top of its range may be longer still).

    Raises
    ------
    ShapeError
        Wrong shapes, ``u`` and ``y`` of different lengths or joint counts, or fewer samples than
        ``n_t + n_g + 2 (n_g + 1)`` at ``period`` for the largest candidate order (with the
        default ``max_n_g``: than ``2 (max_n_t + 1)``).
    NonFiniteError
        NaN or inf in ``u`` or ``y``.
    ExcitationError
        A joint with constant commands or measurements, commands whose first 20 lags are nearly
        collinear (a smooth motion without stochastic excitation), or measurements of which the
        chosen model explains less than ``MIN_EXPLAINED`` (half) of the variance.
    ValueError
        ``dt`` not positive, ``period`` not a multiple of it, orders out of range.
    """
    owner = "dt"
    if dt is None:
        for name, series in (("u", u), ("y", y)):
            if carried_period(series) is not None:
                dt, owner = carried_period(series), f"the period of {name}"
                break
        else:
            raise ValueError("dt: expected the sample period (s) of u and y, got None (u and y carry no period)")
    dt = check_dt("dt", dt)
    check_period("u", u, dt, owner=owner)
    check_period("y", y, dt, owner=owner)
    u = as_signal("u", u)
    y = as_signal("y", y, n_joints=u.shape[1])
    if y.shape[0] != u.shape[0]:
        raise ShapeError(f"y: expected {u.shape[0]} samples like u, got {y.shape[0]}")
    n_t_cands = _candidates("n_t", n_t, max_n_t, 0)
    given_g = n_g is not None or max_n_g is not None
    if given_g:
        n_g_cands = _candidates("n_g", n_g, max_n_g, 1)
    # the default period: the shortest multiple of dt at which every impulse response fits (the
    # truncation warning's own advice), dt when n_g is given
    searched = n_g is None and (max_n_g is None or as_count("max_n_g", max_n_g, minimum=1) > 1)
    strides = range(1, MAX_STRIDE + 1) if period is None and searched else (as_stride("period", period, dt),)
    fits: list = []
    chosen = strides[0]
    for stride in strides:
        ud, yd = u[::stride], y[::stride]
        if given_g:
            minimum = max(n_t_cands) + max(n_g_cands) + 2 * (max(n_g_cands) + 1)
            what = f"n_t up to {max(n_t_cands)} and n_g up to {max(n_g_cands)}"
        else:  # what the samples support: n_t + n_g up to half of them
            minimum = 2 * (max(n_t_cands) + 1)
            what = f"n_t up to {max(n_t_cands)} (and n_g up to half the samples less n_t)"
        if ud.shape[0] < minimum:
            if fits:  # longer periods leave too few samples: keep the last that fitted
                break
            raise ShapeError(
                f"u: too few samples for the model order: {what} need at "
                f"least {minimum} samples at the model period {stride * dt:g} s ({(minimum - 1) * stride + 1} at dt), got {ud.shape[0]}"
            )
        stride_g = n_g_cands if given_g else tuple(range(1, ud.shape[0] // 2 - max(n_t_cands) + 1))
        try:
            fits, chosen = [_fit_joint(ud[:, j], yd[:, j], n_t_cands, stride_g, j) for j in range(u.shape[1])], stride
        except ExcitationError:
            if fits:  # the data do not carry a longer period: keep the last that fitted
                break
            raise
        if not any(fit[4].at_bound or fit[4].chosen[1] > PERIOD_TAPS for fit in fits):
            break
    n_ts, gs, g0s, sigmas, selections = zip(*fits)
    for what, at_top, advice in (
        (
            "n_g",
            [sel.at_bound for sel in selections],
            "their impulse responses may be truncated; identify at a longer period, with a larger max_n_g or from a longer run",
        ),
        ("n_t", [sel.n_t_at_bound for sel in selections], "their dead times may be longer; search a larger max_n_t"),
    ):
        joints = [j for j, hit in enumerate(at_top) if hit]
        if joints:
            top = max(getattr(selections[joints[0]], f"{what}_candidates"))
            warnings.warn(f"identify: joints {joints} chose {what} = {top}, the top of the search: {advice}", stacklevel=2)
    return JointModels(dt=chosen * dt, command_dt=dt, n_t=n_ts, g=gs, g0=np.array(g0s), noise_std=np.array(sigmas), selection=selections)
