"""The quick demo end to end: structure of its JSON and sane orders of magnitude."""

import json

import pytest

from pathlearn.cli import main
from pathlearn.reports import PAPER

CRITERIA = [f"joint{j}_mrad" for j in range(1, 7)] + ["pose_mm", "path_mm", "trailing_mm"]


@pytest.fixture(scope="module")
def demo(tmp_path_factory):
    out = tmp_path_factory.mktemp("demo")
    assert main(["demo", "--quick", "--no-progress", "--out", str(out), "--json", str(out / "numbers.json"), "--seed", "3"]) == 0
    return out, json.loads((out / "numbers.json").read_text())


def test_json_layout(demo):
    _, r = demo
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
    assert r["runtime_s"] > 0 and r["seed"] == 3 and r["quick"] is True


def test_learning_reduces_the_error_by_orders_of_magnitude(demo):
    _, r = demo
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


def test_outputs_are_written(demo):
    out, _ = demo
    report = (out / "report.md").read_text()
    assert "## Table 1" in report and "## Table 2" in report
    for name in ("fig2_projection.png", "fig5_error_along_circle.png", "learning_curve.png", "table2_feedforward.png", "table2_error_along_paths.png", "fig7_sensed_minus_measured.png"):
        assert (out / name).stat().st_size > 10_000
        assert f"({name})" in report
