"""TimeSeries: an ndarray that keeps its period exactly where the sampling grid is kept."""

import pickle

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

import pathlearn as pl


@pytest.fixture
def q():
    return pl.TimeSeries(np.arange(60.0).reshape(10, 6), dt=0.004)


@pytest.mark.parametrize(
    "op",
    [
        lambda q: q + 0.1,
        lambda q: 2 * q - q,
        lambda q: np.sin(q),
        lambda q: q[2:8],
        lambda q: q[:, 3],
        lambda q: q[..., :2],
        lambda q: q.copy(),
        lambda q: np.copy(q),
        lambda q: np.clip(q, 0, 1),
        lambda q: np.unwrap(q, axis=0),
        lambda q: np.cumsum(q, axis=0),
        lambda q: q.reshape(10, 6),
        lambda q: q.astype(np.float32),
        lambda q: q.sum(axis=1),
        lambda q: np.linalg.norm(q, axis=1),
        lambda q: np.mean(q, axis=-1),
        lambda q: q @ np.ones(6),
        lambda q: np.where(q > 3, q, 0.0),
    ],
)
def test_operations_on_the_same_grid_keep_the_period(q, op):
    out = op(q)
    assert isinstance(out, pl.TimeSeries) and out.dt == 0.004


@pytest.mark.parametrize(
    "op",
    [
        lambda q: q[::2],
        lambda q: q[::-1][::3],
        lambda q: q[[0, 2, 4]],
        lambda q: q[q[:, 0] > 10],
        lambda q: q[None],
        lambda q: q.T,
        lambda q: q.transpose(),
        lambda q: np.transpose(q),
        lambda q: q.swapaxes(0, 1),
        lambda q: q.reshape(-1),
        lambda q: q.ravel(),
        lambda q: q.repeat(2, axis=0),
        lambda q: np.repeat(q, 2, axis=0),
        lambda q: np.diff(q, axis=0),
        lambda q: np.concatenate([q, q]),
        lambda q: q.mean(axis=0),
        lambda q: np.sum(q, axis=0),
        lambda q: np.add.reduce(q, axis=0),
        lambda q: q.T @ q,
        lambda q: q[:1] + np.zeros((10, 6)),
        lambda q: np.zeros_like(q, shape=(5, 6)),
        lambda q: np.where(q[:, 0] > 3)[0],
        lambda q: q[:, 0].argsort(),
        lambda q: np.sort(q, axis=0),
    ],
)
def test_operations_that_change_the_grid_drop_the_period(q, op):
    out = op(q)
    assert getattr(out, "dt", None) is None


def test_reductions_to_scalars_are_plain_numbers(q):
    assert type(q.sum()) is np.float64 and type(q[3, 2]) is np.float64
    assert float(np.max(q)) == 59.0


def test_two_periods_do_not_mix(q):
    other = pl.TimeSeries(np.zeros((10, 6)), dt=0.008)
    with pytest.raises(pl.PeriodError, match="numpy.subtract: combines series sampled every 0.004 s and every 0.008 s"):
        q - other
    with pytest.raises(pl.PeriodError, match="numpy.concatenate"):
        np.concatenate([q, other])
    assert (q - np.zeros((10, 6))).dt == 0.004  # a bare array takes the series' period


def test_sorting_in_place_along_time_drops_the_period(q):
    rows = q.copy()
    rows.sort(axis=1)  # each sample's values sorted: still on the grid
    assert rows.dt == 0.004
    column = q[:, 2].copy()
    column.sort()
    assert column.dt is None
    q.partition(3, axis=0)
    assert q.dt is None


def test_assigning_a_series_of_another_period_is_refused(q):
    with pytest.raises(pl.PeriodError, match="setitem: assigns a series sampled every 0.008 s into one sampled every 0.004 s"):
        q[...] = pl.TimeSeries(np.zeros((10, 6)), dt=0.008)
    q[2:4] = np.ones((2, 6))  # a bare array is taken at the series' period
    q[:] = q + 1.0
    assert q.dt == 0.004
    with pytest.raises(pl.PeriodError, match="numpy.clip"):
        np.clip(q, a_min=pl.TimeSeries(np.zeros((10, 6)), dt=0.008), a_max=1.0)  # keyword arguments too


def test_period_survives_pickling_and_views_share_data(q):
    back = pickle.loads(pickle.dumps(q))
    assert back.dt == 0.004
    np.testing.assert_array_equal(back, q)
    view = q[1:3]
    view[0, 0] = -1.0
    assert q[1, 0] == -1.0


def test_bare_arrays_come_out_of_asarray(q):
    assert type(np.asarray(q)) is np.ndarray and type(np.array(q)) is np.ndarray


def test_bad_period_is_refused():
    with pytest.raises(ValueError, match="dt: expected a finite number > 0, got -1"):
        pl.TimeSeries(np.zeros(3), dt=-1)
    assert pl.TimeSeries(np.zeros(3), dt=None).dt is None


def test_run_arrays_carry_the_runs_period_and_are_read_only():
    run = pl.Run(dt=0.012, command=np.zeros((5, 2)), measured=np.ones((5, 2)))
    for arr in (run.command, run.measured):
        assert arr.dt == 0.012
        with pytest.raises(ValueError):
            arr[0, 0] = 1.0


@given(start=st.integers(0, 9), stop=st.integers(0, 10), step=st.sampled_from([None, 1, 2, 3, -1]))
def test_row_slices_keep_the_period_only_when_contiguous_and_forward(start, stop, step):
    q = pl.TimeSeries(np.zeros((10, 2)), dt=0.008)
    out = q[start:stop:step]
    assert out.dt == (0.008 if step in (None, 1) else None)
