"""Eq. (1) re-estimated from executions of one path: every learning run is identification data.

The paper's abstract: the model "is estimated from the path's own motion". Runs ``i`` of the
same path differ only in their commands, so the differences to a reference run ``r``,

.. math:: y_i(m) - y_r(m) = \\sum_{l=1}^{n_g} g_l\\,\\big(u_i - u_r\\big)(m - n_t - l) + v(m),

carry the joint's response to the command changes along this very path, free of everything the
runs share (gravity, the path's own friction, the bias ``g0``). Each difference starts at rest
(before its first sample it equals its first sample, as :meth:`JointModels.predict` assumes).
The dead time and the number of taps are chosen by the Bayesian information criterion as in
:func:`~pathlearn.identify`, the taps are the least-squares fit of all differences stacked; when
the best ``n_g`` is the top of its search the search is doubled (a longer impulse response)
while the data allow. A second pass weights each difference by the inverse of its residual
variance under the first fit: differences the linear model explains worse (the large
corrections of the first iterations, where friction and gears are least linear) count less
than the small ones near the converged commands, which the learning corrects next.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from scipy.linalg import solve_triangular

from .._validation import as_count, as_signal
from ..errors import ExcitationError, ShapeError
from ..estimation import LS_FLOOR
from .model import JointModels, Selection

__all__ = ["refine", "MAX_REFINED_N_G"]

#: Largest number of taps a refined joint may get (the learning's cost grows as n_g²).
MAX_REFINED_N_G = 64
#: Equations per parameter the data must give for a candidate order to be searched.
_EQUATIONS_PER_PARAMETER = 4
#: Relative ridge on the normal equations (their mean diagonal times this): keeps lags that
#: smooth corrections leave nearly collinear solvable, far below any tap that matters.
_RIDGE = 1e-10
#: Smallest residual variance of a difference, relative to the largest, in its weight.
_WEIGHT_FLOOR = 1e-6


def _lags(du: np.ndarray, n_lags: int) -> np.ndarray:
    """(M, n_lags): column l holds ``du(m - 1 - l)`` for every ``m``, ``du`` before 0 being ``du[0]`` (rest)."""
    padded = np.concatenate([np.full(n_lags, du[0]), du])
    return np.stack([padded[n_lags - 1 - lag : n_lags - 1 - lag + du.size] for lag in range(n_lags)], axis=1)


def _search(gram: np.ndarray, cross: np.ndarray, total: float, n_eq: int, n_t_cands: tuple, n_g_cands: tuple) -> np.ndarray:
    """BIC of every (n_t, n_g), from the normal equations of all lags (``gram = LᵀL``,
    ``cross = Lᵀ dy``, ``total = dyᵀdy``). The models of one dead time are nested in ``n_g``:
    one Cholesky factor of their largest Gram matrix gives the residual of every ``n_g``."""
    floor = n_eq * (LS_FLOOR * np.sqrt(total / n_eq)) ** 2
    top = max(n_g_cands)
    criterion = np.empty((len(n_t_cands), len(n_g_cands)))
    for a, n_t in enumerate(n_t_cands):
        block = gram[n_t : n_t + top, n_t : n_t + top]
        factor = np.linalg.cholesky(block + _RIDGE * np.trace(block) / top * np.eye(top))
        explained = np.cumsum(solve_triangular(factor, cross[n_t : n_t + top], lower=True) ** 2)
        for b, n_g in enumerate(n_g_cands):
            rss = max(total - float(explained[n_g - 1]), floor)
            criterion[a, b] = n_eq * np.log(rss / n_eq) + n_g * np.log(n_eq)
    return criterion


def refine(model: JointModels, commands: Sequence, measured: Sequence, *, reference: int, joints=None, max_n_t: int | None = None) -> JointModels:
    """``model`` with the joints ``joints`` re-estimated from runs of one path (see the module notes).

    Parameters
    ----------
    model : JointModels
        The model to refine; its periods are kept, and the joints not refined are unchanged.
    commands, measured : sequences of (N, n_joints) rad
        Commands and measurements of at least two runs of the same path, each at
        ``model.command_dt`` and starting at rest at its first command (e.g. ``learned.runs``).
    reference : int
        Index of the run the others are compared with (``learn_path`` uses the best so far).
    joints : sequence of int, optional
        Joints to re-estimate (default: all).
    max_n_t : int, optional
        Largest dead time searched, samples of ``model.dt``; default the model's dead time of the
        joint plus 3.

    Returns
    -------
    JointModels
        For each refined joint: the chosen ``n_t`` and taps ``g`` (``n_g`` from 1 up to
        :data:`MAX_REFINED_N_G`, as far as the data allow), ``g0`` unchanged (differences do not
        see it), ``noise_std`` the residual standard deviation of the differences (the harmonic
        mean of their variances) divided by √2 (the noise of one run) and a :class:`Selection`
        of the (weighted) search.

    Raises
    ------
    ShapeError
        Fewer than two runs, runs of other shapes, or too few samples for any model.
    ExcitationError
        A joint whose commands are the same in every run (nothing to learn from).
    ValueError, IndexError
        ``reference`` or ``joints`` out of range.
    """
    if not isinstance(model, JointModels):
        raise TypeError(f"model: expected JointModels, got {type(model).__name__}")
    n = model.n_joints
    if len(commands) != len(measured):
        raise ShapeError(f"measured: expected {len(commands)} runs like commands, got {len(measured)}")
    if len(commands) < 2:
        raise ShapeError(f"commands: expected at least two runs of the path, got {len(commands)}")
    u = [as_signal(f"commands[{i}]", c, n_joints=n) for i, c in enumerate(commands)]
    y = [as_signal(f"measured[{i}]", m, n_joints=n) for i, m in enumerate(measured)]
    for i, (ui, yi) in enumerate(zip(u, y)):
        if ui.shape != u[0].shape or yi.shape != u[0].shape:
            raise ShapeError(f"commands[{i}], measured[{i}]: expected shape {u[0].shape} like commands[0], got {ui.shape} and {yi.shape}")
    reference = as_count("reference", reference)
    if reference >= len(u):
        raise ValueError(f"reference: expected a run index below {len(u)}, got {reference}")
    joints = tuple(range(n)) if joints is None else tuple(as_count("joints", j) for j in joints)
    if any(j >= n for j in joints):
        raise ValueError(f"joints: expected joints below {n}, got {joints}")
    stride = model.stride
    others = [i for i in range(len(u)) if i != reference]
    n_t, g, noise, selection = list(model.n_t), list(model.g), model.noise_std.copy(), list(model.selection)
    for j in joints:
        du = [u[i][::stride, j] - u[reference][::stride, j] for i in others]
        dys = [y[i][::stride, j] - y[reference][::stride, j] for i in others]
        n_eq = sum(d.size for d in dys)
        if not any(np.ptp(d) > 1e-9 * np.max(np.abs(d)) for d in du):  # constant up to rounding
            raise ExcitationError(f"commands: joint {j} changed by a constant in every run: nothing to refine its model from")
        top_t = model.n_t[j] + 3 if max_n_t is None else as_count("max_n_t", max_n_t)
        n_t_cands = tuple(range(top_t + 1))
        budget = min(MAX_REFINED_N_G, n_eq // _EQUATIONS_PER_PARAMETER, du[0].size - top_t - 1)
        if budget < 1:
            raise ShapeError(f"commands: {du[0].size} samples per run at the model period are too few to refine joint {j}")
        top_g = min(max(2 * model.n_g[j], 16), budget)
        lags = [_lags(d, top_t + budget) for d in du]
        grams = np.stack([x.T @ x for x in lags])
        crosses = np.stack([x.T @ d for x, d in zip(lags, dys)])
        totals = np.array([float(d @ d) for d in dys])
        weights = np.ones(len(dys))
        for _ in range(2):  # unweighted, then each difference weighted by its own residual level
            gram, cross, total = np.tensordot(weights, grams, 1), weights @ crosses, float(weights @ totals)
            while True:
                n_g_cands = tuple(range(1, top_g + 1))
                criterion = _search(gram, cross, total, n_eq, n_t_cands, n_g_cands)
                chosen_t, chosen_g = Selection(n_t_cands, n_g_cands, criterion, n_eq, 1.0).chosen
                if chosen_g < top_g or top_g == budget:
                    break
                top_g = min(2 * top_g, budget)  # the best is the top: a longer impulse response
            cols = slice(chosen_t, chosen_t + chosen_g)
            block = gram[cols, cols]
            theta = np.linalg.solve(block + _RIDGE * np.trace(block) / chosen_g * np.eye(chosen_g), cross[cols])
            residuals = totals - 2.0 * crosses[:, cols] @ theta + np.einsum("i,kij,j->k", theta, grams[:, cols, cols], theta)
            variance = np.maximum(residuals, 0.0) / du[0].size
            # a difference the linear model explains worse (large corrections, where friction and
            # gears are least linear) counts less; the weights are normalised to a mean of one
            weights = 1.0 / np.maximum(variance, _WEIGHT_FLOOR * variance.max() + np.finfo(float).tiny)
            weights *= len(weights) / weights.sum()
        window = gram[:top_g, :top_g]
        scale = np.sqrt(np.maximum(np.diag(window), np.finfo(float).tiny))
        eig = np.linalg.eigvalsh(window / np.outer(scale, scale))
        condition = float(np.sqrt(eig[-1] / eig[0])) if eig[0] > 0 else np.inf
        n_t[j], g[j] = chosen_t, theta
        noise[j] = float(np.sqrt(len(variance) / np.sum(1.0 / np.maximum(variance, np.finfo(float).tiny)) / 2.0))
        if selection:
            selection[j] = Selection(n_t_cands, n_g_cands, criterion, n_eq, condition)
    return JointModels(
        dt=model.dt,
        command_dt=model.command_dt,
        n_t=tuple(n_t),
        g=tuple(g),
        g0=model.g0,
        noise_std=noise,
        selection=tuple(selection),
        joint_names=model.joint_names,
    )
