"""LearnResult.save / load: every run and the history come back exactly, whatever the runs hold."""

from __future__ import annotations

import numpy as np
import pytest

import pathlearn as pl
from pathlearn.robots import Action

G = ([0.2, 0.5, 0.3], [0.6, 0.4])


def _learned_plant() -> pl.LearnResult:
    plant = pl.sim.LinearPlant(G, n_t=(2, 1), noise_std=2e-5, resolution=1e-5, seed=3)
    model = pl.JointModels(dt=0.008, command_dt=0.008, n_t=(2, 1), g=([0.25, 0.45, 0.3], [0.5, 0.5]), g0=[0.0, 0.0], noise_std=[2e-5, 2e-5])
    t = np.arange(120) * 0.008
    q = np.column_stack([0.3 * np.sin(np.pi * t / t[-1]) ** 2, -0.2 * np.sin(2 * np.pi * t / t[-1])])
    return pl.learn_path(plant, q, model, iterations=3, patience=None, progress=False)


def assert_same(a: pl.LearnResult, b: pl.LearnResult) -> None:
    assert (b.best_iteration, b.stop_reason, len(b.runs), len(b.history)) == (a.best_iteration, a.stop_reason, len(a.runs), len(a.history))
    assert b.speed_scale == a.speed_scale and isinstance(b.speed_scale, float)
    for ra, rb in zip(a.runs, b.runs):
        assert (rb.dt, rb.lead_in, rb.safety) == (ra.dt, ra.lead_in, ra.safety)
        for name in ("command", "measured", "true", "wrench", "received", "latency", "late", "missed", "sequence"):
            va, vb = getattr(ra, name), getattr(rb, name)
            assert (va is None) == (vb is None), name
            if va is not None:
                np.testing.assert_array_equal(vb, va, err_msg=name)
                assert vb.dtype == va.dtype and vb.dt == va.dt and not vb.flags.writeable, name
    for ha, hb in zip(a.history, b.history):
        assert (hb.index, hb.accepted, hb.criterion, hb.limited, hb.actions) == (ha.index, ha.accepted, ha.criterion, ha.limited, ha.actions)
        np.testing.assert_array_equal(hb.joint_mean, ha.joint_mean)
        np.testing.assert_array_equal(hb.joint_max, ha.joint_max)
        for part, names in (("update", ("noise_std", "prior_std", "smoothness", "step")), ("cartesian", ("joint", "pose", "path", "trailing"))):
            pa, pb = getattr(ha, part), getattr(hb, part)
            assert (pa is None) == (pb is None), part
            for name in names if pa is not None else ():
                np.testing.assert_array_equal(getattr(pb, name), getattr(pa, name), err_msg=f"{part}.{name}")


def test_a_learned_plant_round_trips_exactly(tmp_path):
    learned = _learned_plant()
    written = learned.save(tmp_path / "learned")
    assert written == tmp_path / "learned.npz"
    back = pl.LearnResult.load(written)
    assert_same(learned, back)
    np.testing.assert_array_equal(back.commands, learned.commands)


def test_a_learned_r3_path_keeps_its_cartesian_errors_and_limits_notes(tmp_path):
    robot = pl.sim.ManutecR3(seed=1)
    model = pl.JointModels(dt=0.008, command_dt=0.008, n_t=(1,) * 6, g=([1.0],) * 6, g0=[0.0] * 6, noise_std=[1e-5] * 6)
    q0 = robot.home
    t = np.arange(150) * 0.008
    q = q0 + 0.05 * np.sin(np.pi * t / t[-1])[:, None] ** 2 * np.arange(1, 7)
    learned = pl.learn_path(robot, q, model, iterations=2, max_deviation=1e-4, progress=False)
    assert learned.history[0].cartesian is not None and any(it.limited for it in learned.history)
    back = pl.LearnResult.load(learned.save(tmp_path / "r3.npz"))
    assert_same(learned, back)
    assert back.runs[0].true is not None


def test_controller_fields_and_safety_actions_round_trip(tmp_path):
    n = 6
    cmd = np.linspace(0, 1e-3, n)[:, None] * np.ones((1, 2))
    run = pl.Run(
        dt=0.004,
        command=cmd,
        measured=cmd - 1e-5,
        received=np.arange(n) * 0.004,
        latency=np.full(n, 2e-4),
        late=np.array([False, True, False, False, False, False]),
        missed=np.array([0, 0, 2, 0, 0, 0]),
        sequence=np.arange(n) + 2**32 - 3,
        safety=((-1, Action("braking", (0, 1), ("missed",))), (3, Action("clamped", (1,), ("speed", "acceleration")))),
        lead_in=2,
        wrench=np.ones((n, 6)),
    )
    it = pl.learning.Iteration(0, True, float("inf"), np.zeros(2), np.ones(2), ("joint 2 clamped",), None, None)
    result = pl.LearnResult(runs=(run,), history=(it,), best_iteration=0, stop_reason="done")
    back = pl.LearnResult.load(result.save(tmp_path / "one.npz"))
    assert_same(result, back)
    assert isinstance(back.runs[0].safety[1][1], Action)


def test_actions_and_speed_scale_round_trip_and_version_1_files_read(tmp_path):
    import json

    run = pl.Run(dt=0.008, command=np.zeros((3, 1)), measured=np.zeros((3, 1)))
    first = pl.learning.Iteration(0, True, 2.0, np.zeros(1), np.zeros(1), (), None, None)
    it = pl.learning.Iteration(1, True, 1.0, np.zeros(1), np.zeros(1), (), None, None, ("joint 0 stalled: model refined", "second"))
    result = pl.LearnResult(runs=(run, run), history=(first, it), best_iteration=1, stop_reason="done; the joint limits hold", speed_scale=0.8125)
    path = result.save(tmp_path / "acts.npz")
    back = pl.LearnResult.load(path)
    assert_same(result, back)
    assert back.history[1].actions == ("joint 0 stalled: model refined", "second") and back.speed_scale == 0.8125
    with np.load(path) as data:  # the same file as version 1 wrote it: no actions, no speed_scale
        arrays = {k: data[k] for k in data.files}
    meta = json.loads(str(arrays["metadata"]))
    meta["format_version"] = 1
    del meta["speed_scale"]
    for h in meta["history"]:
        del h["actions"]
    arrays["metadata"] = np.array(json.dumps(meta))
    np.savez(tmp_path / "v1.npz", **arrays)
    old = pl.LearnResult.load(tmp_path / "v1.npz")
    assert old.speed_scale == 1.0 and all(h.actions == () for h in old.history) and old.stop_reason == result.stop_reason


@pytest.mark.parametrize(
    "edit, match",
    [
        (lambda m: {**m, "best_iteration": 5}, "best_iteration: expected an integer in 0..0"),
        (lambda m: {**m, "history": []}, "1 runs and 0 iterations"),
        (lambda m: {**m, "runs": [{**m["runs"][0], "arrays": ["command"]}]}, "run 0 lists the arrays"),
        (lambda m: {**m, "runs": [{**m["runs"][0], "dt": -1}]}, "run 0: dt"),
        (lambda m: {**m, "speed_scale": 1.5}, r"speed_scale: expected a number in \(0, 1\], got 1.5"),
        (lambda m: {**m, "speed_scale": "0.5"}, "speed_scale: expected a number"),
        (lambda m: {**{k: v for k, v in m.items() if k != "speed_scale"}}, "the key 'speed_scale' is missing"),
        (lambda m: {**m, "history": [{**m["history"][0], "actions": None}]}, "NoneType"),
    ],
)
def test_inconsistent_files_are_format_errors_naming_the_file(tmp_path, edit, match):
    import json

    run = pl.Run(dt=0.008, command=np.zeros((3, 1)), measured=np.zeros((3, 1)))
    it = pl.learning.Iteration(0, True, 1.0, np.zeros(1), np.zeros(1), (), None, None)
    good = pl.LearnResult(runs=(run,), history=(it,), best_iteration=0, stop_reason="done").save(tmp_path / "good.npz")
    with np.load(good) as data:
        arrays = {k: data[k] for k in data.files}
    arrays["metadata"] = np.array(json.dumps(edit(json.loads(str(arrays["metadata"])))))
    bad = tmp_path / "bad.npz"
    np.savez(bad, **arrays)
    with pytest.raises(pl.FormatError, match=match) as info:
        pl.LearnResult.load(bad)
    assert str(bad) in str(info.value)
