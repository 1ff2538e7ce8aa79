"""The quick demo end to end: structure of its JSON, sane orders of magnitude, and the JSON, the
report and the printed tables reading the same typed results."""

import numpy as np
import pytest

import pathlearn as pl
from pathlearn.reports import PAPER, format_beyond_paper, format_beyond_suite, format_table1, format_table2, format_table3, format_true_accuracy
from pathlearn.reports.figures import FIGURES
from pathlearn.reports.generalization import SUITE
from pathlearn.reports.json_layout import demo_json

CRITERIA = [f"joint{j}_mrad" for j in range(1, 7)] + ["pose_mm", "path_mm", "trailing_mm"]


def test_json_layout(quick_demo):
    r = quick_demo.json
    assert set(r["table1"]) == {"without", "commands", "feedforward"}
    for column in r["table1"].values():
        assert list(column) == CRITERIA
    assert [(row["path"], row["speed_mm_s"]) for row in r["table2"]] == [(row["path"], row["speed_mm_s"]) for row in PAPER["table2"]]
    for row in r["table2"]:
        assert set(row) == {"path", "speed_mm_s", "without_mm", "feedforward_mm"}
    assert set(r["true"]) == {"table1", "table2"}
    assert list(r["true"]["table1"]["commands"]) == CRITERIA
    assert r["paper"] == PAPER
    assert [(row["test"], row["speed_mm_s"], row["controller"]) for row in r["table3"]] == [
        (row["test"], row["speed_mm_s"], row["controller"]) for row in PAPER["table3"]
    ]
    for row in r["table3"]:
        assert set(row) == {"test", "speed_mm_s", "controller", "measured_mm", "contour_difference_mm", "sensed_total_mm", "true_mm"}
    assert r["table3"][0]["contour_difference_mm"] is None
    assert len(r["force_terms"]["with_force_terms_mm"]) == len(r["force_terms"]["without_force_terms_mm"])
    assert r["runtime_s"] > 0 and r["seed"] == quick_demo.seed and r["quick"] is True


def test_json_is_the_typed_result(quick_demo):
    """Every number in the JSON comes from the DemoResult the command line got (runtime aside)."""
    r, demo = quick_demo.json, quick_demo.result
    assert r == demo_json(demo, r["runtime_s"])
    assert r["table1"]["commands"]["pose_mm"] == demo.table1.commands.encoders.pose_mean * 1e3
    assert r["table2"][3]["feedforward_mm"] == demo.table2[3].feedforward.encoders.pose_mean * 1e3
    assert r["true"]["table2"][0]["without_mm"] == demo.table2[0].without.true.pose_mean * 1e3
    assert r["table3"][6]["measured_mm"] == demo.table3.rows[6].errors.measured_mm


def test_table1_reuses_the_errors_learning_computed(quick_demo):
    learned = quick_demo.result.table1.learning.learned
    assert quick_demo.result.table1.without.encoders is learned.history[0].cartesian
    assert quick_demo.result.table1.commands.encoders is learned.history[learned.best_iteration].cartesian


def test_learning_reduces_the_error_by_orders_of_magnitude(quick_demo):
    r = quick_demo.json
    t1 = r["table1"]
    assert 5.0 < t1["without"]["pose_mm"] < 60.0  # tens of ms lag at 375 mm/s
    assert t1["commands"]["pose_mm"] < t1["without"]["pose_mm"] / 20
    assert t1["feedforward"]["pose_mm"] < t1["without"]["pose_mm"] / 10
    for row in r["table2"]:
        assert row["feedforward_mm"] < row["without_mm"] / 5, row
    t3 = {row["test"]: row for row in r["table3"]}
    assert t3[3]["measured_mm"] < t3[7]["measured_mm"]  # feedforward beats the original controller at 125 mm/s
    learning = r["learning"]["table1"]
    assert learning["pose_mm"][0] == pytest.approx(t1["without"]["pose_mm"])
    assert learning["pose_mm"][learning["best_iteration"]] == pytest.approx(t1["commands"]["pose_mm"])


def test_diagnosis_of_every_table2_row(quick_demo):
    rows = quick_demo.json["diagnosis"]["table2"]
    assert [(d["path"], d["speed_mm_s"]) for d in rows] == [(p["path"], p["speed_mm_s"]) for p in PAPER["table2"]]
    for d, row in zip(rows, quick_demo.result.table2):
        joint_mean = row.feedforward.encoders.joint_mean
        assert d["joint"] == int(joint_mean.argmax()) + 1 and d["joint_mean_mrad"] == pytest.approx(joint_mean.max() * 1e3)
        assert sum(d["pose_by_quarter_mm"]) / 4 == pytest.approx(row.table()["feedforward_mm"], rel=1e-2)  # quarters of near-equal size


def test_outputs_are_written(quick_demo):
    out, r = quick_demo.out, quick_demo.json
    report = (out / "report.md").read_text()
    assert "## Table 1" in report and "## Table 2" in report
    assert format_table1(r["table1"]) in report
    assert f"wall time {r['runtime_s']:.1f} s" in report  # one runtime, measured once
    for name in FIGURES.values():
        assert (out / name).stat().st_size > 10_000
        assert f"({name})" in report


def test_beyond_the_paper_rows(quick_demo):
    """Table 1's circle and every Table 2 row with eq. (4) (the tables' own runs) and ours; the
    suite's test paths (not the validation ones) without, with eq. (4) and with ours."""
    r, demo = quick_demo.json, quick_demo.result
    beyond = r["beyond_the_paper"]
    assert beyond == {"feedforward": beyond["feedforward"], **demo.beyond_the_paper.table()}
    assert beyond["feedforward"] == {
        "n_w": 11,
        "prior": "model",
        "n_r": 19,
        "direction": "held",
        "prior_runs": "the identification run",
        "trained_on": r["feedforward"]["trained_on"],
    }
    paper = beyond["paper_paths"]
    assert [(p["table"], p["path"], p["speed_mm_s"]) for p in paper] == [("Table 1", "hor. circle, gripper downside", 375)] + [
        ("Table 2", row["path"], row["speed_mm_s"]) for row in PAPER["table2"]
    ]
    assert [p["eq4_mm"] for p in paper] == [r["table1"]["feedforward"]["pose_mm"]] + [row["feedforward_mm"] for row in r["table2"]]
    assert [p["paper_mm"] for p in paper] == [PAPER["table1"]["feedforward"]["pose_mm"]] + [row["feedforward_mm"] for row in PAPER["table2"]]
    tests = [c for c in SUITE if c.group == "test"]
    assert [(t["path"], t["speed_mm_s"], t["payload_kg"]) for t in beyond["test_paths"]] == [(c.shape, c.speed_mm_s, c.payload) for c in tests]
    for row in paper + beyond["test_paths"]:
        assert 0.0 < row["ours_mm"] < 0.3, row
    for row in beyond["test_paths"]:
        assert row["without_mm"] > 5.0 and row["ours_mm"] < row["without_mm"] / 50, row


def test_ours_is_fitted_as_the_benchmark_fits_it(quick_demo):
    """The run the demo kept is the identification run (the model comes from it), and ours is
    ``Feedforward(n_w=11, prior="model", n_r=19, direction="held")`` fitted to the training path with it as ``prior_runs``."""
    demo = quick_demo.result
    run = demo.identification
    model = pl.identify(run.command, run.measured, dt=run.dt, period=demo.model.dt)
    assert model.n_t == demo.model.n_t and model.n_g == demo.model.n_g
    ours = pl.Feedforward(n_w=11, prior="model", n_r=19, direction="held").fit(
        demo.training.q_des, demo.training.learned.commands, model=demo.model, prior_runs=run
    )
    fitted = demo.beyond_the_paper.feedforward
    assert np.array_equal(ours.r_, fitted.r_) and np.array_equal(ours.r_r_, fitted.r_r_) and fitted.direction == "held"


def test_ours_corrects_the_joint_the_training_path_never_moves(quick_demo):
    """On the line with a tilting tool joint 4 moves; the training path never moves it, so eq. (4)
    keeps it uncorrected (its coefficients are the zero prior) and ours takes them from the
    identification run."""
    demo = quick_demo.result
    assert np.ptp(np.asarray(demo.training.q_des)[:, 3]) < 1e-6
    assert np.all(demo.feedforward.r_[3] == 0.0) and np.any(demo.beyond_the_paper.feedforward.r_[3] != 0.0)
    (tilt,) = [t for t in quick_demo.json["beyond_the_paper"]["test_paths"] if t["path"].startswith("line, tool tilting")]
    assert tilt["eq4_mm"] > tilt["without_mm"] / 5  # eq. (4) leaves most of the error
    assert tilt["ours_mm"] < tilt["eq4_mm"] / 20 and tilt["ours_mm"] < 0.2


def test_beyond_the_paper_in_the_report_and_printed_after_table3(quick_demo):
    out, beyond = quick_demo.out, quick_demo.json["beyond_the_paper"]
    report = (out / "report.md").read_text()
    tables = [format_beyond_paper(beyond["paper_paths"]), format_beyond_suite(beyond["test_paths"])]
    section = report[report.index("## Beyond the paper") : report.index("## What the encoders do not see")]
    for table in tables:
        assert table in section
    assert 'pl.Feedforward(n_w=11, prior="model", n_r=19, direction="held")' in section and "benchmarks/bench_generalization.py" in section
    assert f"({FIGURES['beyond_the_paper']})" in section
    assert (out / FIGURES["beyond_the_paper"]).stat().st_size > 10_000
    printed, r = quick_demo.printed, quick_demo.json
    order = [printed.index(t) for t in (format_table1(r["table1"]), format_table2(r["table2"]), format_table3(r["table3"]), *tables)]
    assert order == sorted(order)


def test_true_accuracy_learns_the_true_error_from_the_tracker(quick_demo):
    """The tracker-learned commands of Table 1's circle are truly accurate where the encoder-learned
    ones are off by the gears' sag; the feedforward trained on the tracker-learned training path,
    without the tracker, takes every Table 2 row far below the paper's feedforward in true error."""
    truth = quick_demo.json["true_accuracy"]
    t1 = truth["table1"]
    assert t1["encoder_learned"]["true_mm"] > 0.9 and t1["tracker_learned"]["true_mm"] < 0.1
    assert t1["tracker_learned"]["encoders_mm"] > 0.9  # the encoders read the deflection compensated
    assert abs(t1["tracker_learned"]["clock_offset_s"] - truth["tracker"]["clock_offset"]) < 5e-4
    for row in truth["table2"]:
        assert row["tracker_trained_true_mm"] < row["encoder_trained_true_mm"] / 3, row
    demo = quick_demo.result.true_accuracy
    assert demo.feedforward.static_ == "gravity" and demo.circle.learned.sensed


def test_true_accuracy_in_the_report_and_printed_last(quick_demo):
    out, truth = quick_demo.out, quick_demo.json["true_accuracy"]
    report = (out / "report.md").read_text()
    section = report[report.index("## True accuracy") : report.index("## Where we fall short")]
    table = format_true_accuracy(truth)
    assert table in section and f"({FIGURES['true_accuracy']})" in section
    assert (out / FIGURES["true_accuracy"]).stat().st_size > 10_000
    printed = quick_demo.printed
    assert printed.index(table) > printed.index(format_beyond_suite(quick_demo.json["beyond_the_paper"]["test_paths"]))
