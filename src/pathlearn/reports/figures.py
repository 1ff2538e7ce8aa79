"""The demo's figures, drawn from its typed results into PNG files (no pyplot, no display needed)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..kinematics.gravity import static_term
from . import plots
from .paper import PAPER
from .results import DemoResult

#: Figure key -> file name in the output folder.
FIGURES = {
    "projection": "fig2_projection.png",
    "error_along_path": "fig5_error_along_circle.png",
    "learning_curve": "learning_curve.png",
    "table2": "table2_feedforward.png",
    "table2_paths": "table2_error_along_paths.png",
    "figure7": "fig7_sensed_minus_measured.png",
    "beyond_the_paper": "beyond_the_paper_test_paths.png",
    "true_accuracy": "true_accuracy_along_circle.png",
    "static_calibration": "static_calibration.png",
}


def write_figures(demo: DemoResult, out: Path) -> list[Path]:
    """Draw the figures :data:`FIGURES` into the folder ``out``; returns their paths."""
    out = Path(out)
    dt = demo.dt

    training = demo.training
    ax = plots.plot_projection(
        demo.kinematics,
        training.q_des,
        {"actual (encoders), before learning": training.learned.runs[0].measured},
        ax=plots.axes(),
        title="Figure 2 analogue: hor. and vert. circles, gripper upside, 500 mm/s",
    )
    plots.save(ax, out / FIGURES["projection"])

    history = demo.table1.learning.learned.cartesian  # each execution's Cartesian errors, from the encoders
    errors = {label: history[i] for i, label in ((0, "before learning"), (1, "after 1st iteration"), (2, "after 2nd iteration")) if i < len(history)}
    ax = plots.plot_error_along_path(errors, dt, ax=plots.axes(), title="Figure 5 analogue: error along Table 1's circle")
    plots.save(ax, out / FIGURES["error_along_path"])

    curves = {"pose error": [e.pose_mean * 1e3 for e in history], "path error": [e.path_mean * 1e3 for e in history]}
    ax = plots.plot_learning_curve(np.arange(len(history)), curves, ax=plots.axes(), title="Learning Table 1's circle: error of each execution")
    plots.save(ax, out / FIGURES["learning_curve"])

    ax = plots.plot_table2([row.table() for row in demo.table2], PAPER["table2"], ax=plots.axes(plots.WIDE))
    plots.save(ax, out / FIGURES["table2"])

    _, axes = plots.grid(len(demo.table2))
    for ax, row in zip(axes, demo.table2):
        plots.plot_error_along_path(
            {"without": row.without.encoders, "feedforward": row.feedforward.encoders}, dt, ax=ax, title=f"{row.path}, {row.speed_mm_s} mm/s"
        )
    plots.save(axes[0], out / FIGURES["table2_paths"])

    t3 = demo.table3
    curves = {f"{v} mm/s": values for v, values in zip(t3.figure7_speeds, t3.figure7_mm)}
    ax = plots.plot_figure7(t3.figure7_angle, curves, ax=plots.axes(), title="Figure 7 analogue: sensed minus measured radial position, learned feedforward")
    plots.save(ax, out / FIGURES["figure7"])

    rows = demo.beyond_the_paper.table()["test_paths"]
    trained_on = f"{demo.training.name} at {demo.training.speed_mm_s} mm/s"
    title = f"Beyond the paper: the suite's test paths, both feedforwards trained on {trained_on} only"
    ax = plots.plot_generalization(rows, ax=plots.axes(plots.WIDE), title=title)
    plots.save(ax, out / FIGURES["beyond_the_paper"])

    truth = demo.true_accuracy
    errors = {
        "encoder-learned commands: true": truth.circle_encoders.true,
        "tracker-learned commands: true": truth.circle_tracker.true,
        "tracker-learned commands: encoders": truth.circle_tracker.encoders,
    }
    ax = plots.plot_error_along_path(errors, dt, ax=plots.axes(), title="True accuracy: Table 1's circle learned from the encoders and from a laser tracker")
    plots.save(ax, out / FIGURES["true_accuracy"])

    ff, rests = truth.feedforward, truth.deflection
    static = static_term(ff.kinematics_, rests.pose, ff.r_g_, ff.r_0_, ff.gravity_)
    predicted = demo.kinematics.position(rests.pose) - demo.kinematics.position(rests.pose - static)
    ax = plots.plot_static_calibration(
        1e3 * rests.distance,
        1e3 * np.linalg.norm(rests.offset - predicted, axis=1),
        ax=plots.axes(),
        title=f"Static calibration: the laser tracker at {rests.n_rests} rests, and what the static term leaves",
    )
    plots.save(ax, out / FIGURES["static_calibration"])
    return [out / name for name in FIGURES.values()]
