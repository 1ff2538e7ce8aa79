import math

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

import pathlearn as pl
from pathlearn.errors import LimitError, NonFiniteError, ShapeError
from pathlearn.robots import Action, SafetyConfig, SafetyState, guard, rearm

DT = 0.004


def _r3_like():
    return pl.JointLimits([-2.9, -2.5, -3.0], [2.9, 2.5, 3.0], [3.0, 1.5, 5.2], [15.0, 15.0, 25.0])


def _run(config, state, proposals, nominals=None):
    """Sent commands (with the state's two commands first), the states and the actions."""
    sent = [state.previous, state.position]
    actions, states = [], []
    for k, x in enumerate(proposals):
        if callable(x):  # a source that reacts to the state
            x = proposals[k] = x(config, state)
        u, state, action = guard(config, state, x, None if nominals is None else nominals[k])
        sent.append(u)
        actions.append(action)
        states.append(state)
    return np.array(sent), states, actions


# -- property tests ---------------------------------------------------------------------------

limits_st = st.integers(1, 4).flatmap(
    lambda n: st.tuples(
        st.lists(st.floats(-3.0, 0.0), min_size=n, max_size=n),
        st.lists(st.floats(0.05, 3.0), min_size=n, max_size=n),
        st.lists(st.floats(0.05, 5.0), min_size=n, max_size=n),
        st.lists(st.floats(0.5, 100.0), min_size=n, max_size=n),
    )
)


def _limits(raw):
    lo, span, speed, acc = (np.array(x) for x in raw)
    return pl.JointLimits(lo, lo + span, speed, acc)


def _proposal_source(draw, n, lo, hi, length):
    """Any source: random values, NaN/inf, huge jumps, stalls (None runs), oscillations."""
    out = []
    while len(out) < length:
        kind = draw(st.sampled_from(["random", "nonfinite", "jump", "stall", "oscillation", "hold", "push"]))
        run = draw(st.integers(1, 40))
        if kind == "random":
            out += [np.array(draw(st.lists(st.floats(-10.0, 10.0), min_size=n, max_size=n))) for _ in range(run)]
        elif kind == "nonfinite":
            x = np.array(draw(st.lists(st.sampled_from([0.0, np.nan, np.inf, -np.inf]), min_size=n, max_size=n)))
            out += [x] * min(run, 3)
        elif kind == "jump":
            out += [np.array(draw(st.lists(st.sampled_from([-1e6, 1e6, -5.0, 5.0]), min_size=n, max_size=n)))] * run
        elif kind == "stall":
            out += [None] * run
        elif kind == "oscillation":
            amp = draw(st.floats(0.0, 4.0))
            period = draw(st.integers(2, 30))
            centre = (lo + hi) / 2
            out += [centre + amp * np.sin(2 * np.pi * k / period + np.arange(n)) for k in range(run)]
        elif kind == "push":  # the largest feasible acceleration toward a limit, every cycle
            sign = np.array(draw(st.lists(st.sampled_from([-1.0, 1.0]), min_size=n, max_size=n)))
            out += [lambda config, state, sign=sign: _push(config, state, sign)] * run
        else:
            out += [np.array(draw(st.lists(st.floats(-3.0, 3.0), min_size=n, max_size=n)))] * run
    return out[:length]


def _push(config, state, sign):
    p, pp = np.array(state.position), np.array(state.previous)
    limits, dt = config.limits, config.dt
    v = np.clip((p - pp) / dt + sign * 0.999 * limits.acceleration * dt, -limits.speed, limits.speed)
    return np.clip(p + v * dt, limits.position_min, limits.position_max)


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(raw=limits_st, dt=st.sampled_from([0.001, 0.004, 0.008, 0.012]), data=st.data())
def test_any_proposals_give_commands_within_the_limits(raw, dt, data):
    limits = _limits(raw)
    n = limits.n_joints
    config = SafetyConfig(limits, dt, watchdog_cycles=data.draw(st.integers(1, 30)))
    frac = np.array(data.draw(st.lists(st.floats(0.0, 1.0), min_size=n, max_size=n)))
    q = limits.position_min + frac * (limits.position_max - limits.position_min)
    speed = np.array(data.draw(st.lists(st.floats(-1.0, 1.0), min_size=n, max_size=n))) * limits.speed
    try:
        state = SafetyState.moving(config, q, speed)
    except LimitError:
        state = SafetyState.at_rest(config, q)
    proposals = _proposal_source(data.draw, n, limits.position_min, limits.position_max, 150)
    sent, states, actions = _run(config, state, proposals)
    limits.check(sent, dt)  # the reference: position, speed, acceleration including the history
    for k, (x, action) in enumerate(zip(proposals, actions)):
        if action.kind == "pass":
            np.testing.assert_array_equal(sent[k + 2], x)
        if states[k].stopped:
            assert action.kind == "stopped"


@settings(max_examples=150, deadline=None)
@given(raw=limits_st, dt=st.sampled_from([0.001, 0.004, 0.008]), data=st.data())
def test_the_deviation_bound_holds_around_a_nominal_at_constant_speed(raw, dt, data):
    # the nominal is feasible and at constant speed (or at rest); the limits are wide enough
    # that neither position limits nor the nominal's own motion leave the command no choice
    limits = _limits(raw)
    n = limits.n_joints
    dev = np.array(data.draw(st.lists(st.floats(0.0, 0.3), min_size=n, max_size=n)))
    config = SafetyConfig(limits, dt, max_deviation=dev)
    steps = 120
    w = np.array(data.draw(st.lists(st.floats(-1.0, 1.0), min_size=n, max_size=n))) * limits.speed
    frac = np.array(data.draw(st.lists(st.floats(0.0, 1.0), min_size=n, max_size=n)))
    travel = np.abs(w) * dt * (steps + 1)
    margin = dev + limits.speed**2 / limits.acceleration + limits.speed * dt
    room = limits.position_max - limits.position_min - 2 * margin - travel
    assume(np.all(room > 0))
    start = limits.position_min + margin + np.where(w < 0, travel, 0.0) + frac * room
    nominals = start + w * dt * np.arange(1, steps + 1)[:, None]
    state = SafetyState.moving(config, start, w)._replace(nominal=tuple(start))
    proposals = _proposal_source(data.draw, n, limits.position_min, limits.position_max, steps)
    sent, _, actions = _run(config, state, proposals, nominals)
    limits.check(sent, dt)
    # braking (a missed or non-finite cycle) ignores the nominal; until the first one the bound holds
    kinds = [a.kind for a in actions]
    first_brake = next((k for k, kind in enumerate(kinds) if kind not in ("pass", "clamped")), steps)
    excess = np.abs(sent[2:] - nominals) - dev
    assert np.all(excess[:first_brake] <= 1e-9 * (1 + dev)), excess[:first_brake].max()
    assert all("deviation-exceeded" not in a.reasons for a in actions[:first_brake])
    # after it, a following cycle beyond the bound says so
    for k in range(first_brake, steps):
        if kinds[k] in ("pass", "clamped") and np.any(excess[k] > 1e-9 * (1 + dev)):
            assert "deviation-exceeded" in actions[k].reasons


# -- pass-through ----------------------------------------------------------------------------


def test_a_feasible_sequence_passes_unchanged_bit_for_bit():
    limits = _r3_like()
    config = SafetyConfig(limits, DT, max_deviation=0.05)
    t = np.arange(1500) * DT
    q = np.array([0.3, -0.2, 1.0]) + 0.5 * np.sin(0.8 * t)[:, None] * np.array([1.0, 0.6, -0.8]) * (1 - np.cos(2 * np.pi * t / t[-1]))[:, None] / 2
    nominal = q + 0.01 * np.sin(3 * t)[:, None]
    state = SafetyState.at_rest(config, q[0])
    sent, _, actions = _run(config, state, q[1:], nominal[1:])
    np.testing.assert_array_equal(sent[2:], q[1:])
    assert all(a is actions[0] and a.kind == "pass" for a in actions)


def test_inputs_are_not_modified_and_the_command_is_read_only():
    limits = _r3_like()
    config = SafetyConfig(limits, DT, max_deviation=[0.1, 0.1, 0.1])
    state = SafetyState.at_rest(config, [0.0, 0.0, 0.0])
    proposed = np.array([1.0, np.nan, 2.0])
    nominal = np.array([0.05, 0.0, 0.0])
    before, before_state = (proposed.copy(), nominal.copy()), state
    for x in (proposed, proposed[[0, 0, 2]]):
        u, new, _ = guard(config, state, x, nominal)
    np.testing.assert_array_equal(proposed, before[0])
    np.testing.assert_array_equal(nominal, before[1])
    assert state == before_state and new is not state
    assert not u.flags.writeable
    with pytest.raises(ValueError):
        u[0] = 1.0


# -- hand-computed cases ---------------------------------------------------------------------


@pytest.mark.parametrize("v, a, dt", [(1.5, 15.0, 0.004), (1.0, 10.0, 0.01), (0.7, 3.0, 0.008), (-2.0, 25.0, 0.001)])
def test_braking_reaches_rest_in_ceil_v_over_a_dt_cycles_at_constant_deceleration(v, a, dt):
    limits = pl.JointLimits([-5.0], [5.0], [3.0], [a])
    config = SafetyConfig(limits, dt, watchdog_cycles=1000)
    state = SafetyState.moving(config, [0.0], [v])
    cycles = math.ceil(abs(v) / (a * dt) - 1e-9)
    sent, _, actions = _run(config, state, [None] * (cycles + 5))
    speed = np.diff(sent[1:, 0]) / dt
    assert np.all(np.abs(speed[: cycles - 1]) > 0) and np.all(speed[cycles:] == 0)
    assert all(x.kind == "braking" and x.reasons == ("missed",) for x in actions)
    k = np.arange(1, cycles + 1)
    speeds = math.copysign(1.0, v) * np.maximum(abs(v) - k * a * dt, 0.0)  # constant deceleration a
    positions = dt * np.cumsum(speeds)
    np.testing.assert_allclose(sent[2 : cycles + 2, 0], positions, atol=1e-12)
    np.testing.assert_allclose(sent[cycles + 1 :, 0], positions[-1], atol=1e-12)
    np.testing.assert_allclose(positions[-1], math.copysign(1.0, v) * dt * np.sum(np.maximum(abs(v) - k * a * dt, 0.0)), atol=1e-15)
    limits.check(sent, dt)


def test_the_manutec_joint_2_needs_25_cycles_to_stop_from_1_5_rad_s():
    config = SafetyConfig(_r3_like(), DT, watchdog_cycles=1000)
    state = SafetyState.moving(config, [0.0, 0.0, 0.0], [0.0, 1.5, 0.0])
    sent, _, _ = _run(config, state, [None] * 30)
    speed = np.diff(sent[1:, 1]) / DT
    assert speed[23] > 0 and np.all(speed[24:] == 0)  # rows 1..25 of braking: the 25th is at rest
    assert sent[-1, 1] == pytest.approx(1.5**2 / (2 * 15.0) - 1.5 * DT / 2, abs=1e-12)


def test_a_jump_becomes_a_ramp_at_the_speed_limit_that_stops_on_the_target():
    limits = pl.JointLimits([-5.0], [5.0], [1.0], [10.0])
    config = SafetyConfig(limits, 0.01)
    state = SafetyState.at_rest(config, [0.0])
    sent, _, actions = _run(config, state, [np.array([2.0])] * 300)
    limits.check(sent, 0.01)
    speed = np.diff(sent[1:, 0]) / 0.01
    # accelerate 0.1 rad/s per cycle to 1 rad/s, cruise, brake, rest on the target
    np.testing.assert_allclose(speed[:10], 0.1 * np.arange(1, 11), atol=1e-12)
    cruise = np.flatnonzero(np.abs(speed - 1.0) < 1e-12)
    assert cruise.size > 150 and np.all(np.diff(cruise) == 1)
    assert np.all(sent[2:, 0] <= 2.0 + 1e-12), "no overshoot"
    assert np.all(sent[-50:, 0] == 2.0)
    assert actions[0] == Action("clamped", (0,), ("speed", "acceleration"))
    assert actions[-1].kind == "pass"


def test_after_clamping_the_command_catches_up_and_follows_bit_for_bit_again():
    limits = pl.JointLimits([-2.0], [2.0], [2.0], [10.0])
    config = SafetyConfig(limits, DT)
    t = np.arange(2000) * DT
    x = np.where(t < 2, 0.5 * np.sin(np.pi * t), 0.0)  # starts at 1.57 rad/s: infeasible from rest
    x[300] += 0.05  # a one-cycle spike
    x = np.where(t >= 2.5, np.minimum(6.5 * (t - 2.5) ** 2, 1.0), x)  # 13 rad/s², 1.3 times the limit
    sent, _, actions = _run(config, SafetyState.at_rest(config, [0.0]), list(x[1:, None]))
    limits.check(sent, DT)
    kinds = np.array([a.kind for a in actions])
    assert np.all(kinds[:10] == "clamped") and kinds[300 - 1] == "clamped"
    assert np.all(kinds[200:290] == "pass") and np.all(kinds[-1000:] == "pass")
    np.testing.assert_array_equal(sent[-1000:, 0], x[-1000:])
    assert any("tracking" in a.reasons for a in actions)


def test_a_speed_toward_a_position_limit_is_reduced_to_what_can_still_stop():
    limits = pl.JointLimits([-1.0], [1.0], [2.0], [10.0])
    config = SafetyConfig(limits, 0.01)
    state = SafetyState.moving(config, [0.0], [2.0])  # stops in 0.2 m at most: 0.19 rad
    sent, _, actions = _run(config, state, [np.array([0.02 * k + 0.02]) for k in range(1, 200)])
    limits.check(sent, 0.01)
    assert sent[:, 0].max() == pytest.approx(1.0, abs=1e-12)
    assert any("position" in a.reasons for a in actions)


def test_moving_refuses_a_state_that_cannot_stop_inside_the_limits():
    config = SafetyConfig(pl.JointLimits([-1.0], [1.0], [2.0], [10.0]), 0.01)
    with pytest.raises(LimitError, match="speed: joint 0 at 0.9 rad moving at 2 rad/s cannot stop before the position limit"):
        SafetyState.moving(config, [0.9], [2.0])
    with pytest.raises(LimitError, match="speed: joint 0 is 3 rad/s, above the limit 2 rad/s"):
        SafetyState.moving(config, [0.0], [3.0])
    with pytest.raises(LimitError, match=r"q: joint 0 is 1.5 rad, outside the position limits \[-1, 1\] rad"):
        SafetyState.at_rest(config, [1.5])


@pytest.mark.parametrize("cycles", [1, 3, 10])
def test_the_watchdog_trips_after_exactly_watchdog_cycles_missed_cycles(cycles):
    limits = _r3_like()
    config = SafetyConfig(limits, DT, watchdog_cycles=cycles)
    state = SafetyState.moving(config, [0.0, 0.0, 0.0], [1.0, -1.0, 0.5])
    bad = [None, np.array([np.nan, 0.0, 0.0])]
    proposals = [bad[k % 2] for k in range(cycles)] + [np.zeros(3)] * 60
    sent, states, actions = _run(config, state, proposals)
    limits.check(sent, DT)
    kinds = [a.kind for a in actions]
    assert kinds[: cycles - 1] == ["braking"] * (cycles - 1)
    assert kinds[cycles - 1 :] == ["stopped"] * (len(proposals) - cycles + 1)
    assert [s.stopped for s in states] == [False] * (cycles - 1) + [True] * (len(proposals) - cycles + 1)
    assert "watchdog" in actions[cycles - 1].reasons
    # stopped: brakes to rest and holds, whatever is proposed
    assert np.all(sent[-10:] == sent[-1])
    armed = rearm(states[-1])
    assert not armed.stopped and armed.missed == 0
    u, _, action = guard(config, armed, sent[-1])
    assert action.kind == "pass"


def test_a_valid_cycle_resets_the_missed_count_and_non_finite_names_the_joints():
    config = SafetyConfig(_r3_like(), DT, watchdog_cycles=3)
    state = SafetyState.at_rest(config, [0.0, 0.0, 0.0])
    proposals = [None, None, np.zeros(3), np.array([0.0, np.inf, np.nan]), None, np.zeros(3)]
    _, states, actions = _run(config, state, proposals)
    assert [s.missed for s in states] == [1, 2, 0, 1, 2, 0]
    assert not any(s.stopped for s in states)
    assert actions[3] == Action("braking", (1, 2), ("non-finite",))
    assert actions[0] == Action("braking", (0, 1, 2), ("missed",))


def test_rearm_is_refused_while_moving():
    config = SafetyConfig(_r3_like(), DT, watchdog_cycles=1)
    state = SafetyState.moving(config, [0.0, 0.0, 0.0], [1.0, 0.0, 0.0])
    _, state, action = guard(config, state, None)
    assert action.kind == "stopped" and state.stopped
    with pytest.raises(RuntimeError, match=r"cannot re-arm while joints \[0\] still move"):
        rearm(state)


def test_the_deviation_bound_clamps_a_correction_and_ramps_it():
    limits = pl.JointLimits([-5.0], [5.0], [2.0], [20.0])
    config = SafetyConfig(limits, 0.01, max_deviation=0.1)
    state = SafetyState.at_rest(config, [0.0])
    sent, _, actions = _run(config, state, [np.array([1.0])] * 100, np.zeros((100, 1)))
    limits.check(sent, 0.01)
    assert np.all(sent[:, 0] <= 0.1 + 1e-12) and sent[-1, 0] == pytest.approx(0.1, abs=1e-12)
    assert "deviation" in actions[-1].reasons and actions[-1].kind == "clamped"


# -- bad configuration and inputs ------------------------------------------------------------


@pytest.mark.parametrize(
    "kwargs, error, match",
    [
        ({"dt": 0.0}, ValueError, "dt: expected a finite number > 0, got 0.0"),
        ({"dt": -0.004}, ValueError, "dt: expected a finite number > 0"),
        ({"max_deviation": -0.1}, ValueError, "max_deviation: expected values >= 0 rad, got -0.1 for joint 0"),
        ({"max_deviation": [0.1, 0.1]}, ShapeError, "max_deviation: expected 3 values, got 2"),
        ({"max_deviation": [0.1, np.nan, 0.1]}, NonFiniteError, "max_deviation: joint 1 is nan"),
        ({"watchdog_cycles": 0}, ValueError, "watchdog_cycles: expected an integer >= 1, got 0"),
        ({"watchdog_cycles": 2.5}, ValueError, "watchdog_cycles: expected an integer >= 1, got 2.5"),
        ({"limits": "r3"}, TypeError, "limits: expected a JointLimits, got str"),
    ],
)
def test_bad_config_is_refused(kwargs, error, match):
    args = {"limits": _r3_like(), "dt": DT, **kwargs}
    with pytest.raises(error, match=match):
        SafetyConfig(**args)


def test_bad_calls_are_refused():
    config = SafetyConfig(_r3_like(), DT)
    state = SafetyState.at_rest(config, [0.0, 0.0, 0.0])
    with pytest.raises(ShapeError, match=r"proposed: expected shape \(3,\), got shape \(2,\)"):
        guard(config, state, [0.0, 0.0])
    with pytest.raises(ValueError, match="nominal: given, but the config has no max_deviation"):
        guard(config, state, np.zeros(3), np.zeros(3))
    with pytest.raises(ShapeError, match="q: expected 3 values, got 2"):
        SafetyState.at_rest(config, [0.0, 0.0])
    other = SafetyConfig(_r3_like(), DT, max_deviation=0.1)
    with pytest.raises(NonFiniteError, match="nominal: joint 2 is nan"):
        guard(other, state, np.zeros(3), [0.0, 0.0, np.nan])
    with pytest.raises(ShapeError, match="state: expected a state of 3 joints, got 1"):
        guard(config, SafetyState.at_rest(SafetyConfig(pl.JointLimits([-1.0], [1.0], [1.0], [1.0]), DT), [0.0]), np.zeros(3))
