"""Write the demo's outputs: JSON with every number, PNG figures, and a Markdown report."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from . import experiments as ex
from . import plots
from .demo import DemoResult
from .paper import PAPER
from .tables import format_table1, format_table2, format_table3


def write_json(results: dict, path) -> Path:
    """Write ``results`` as indented JSON to ``path`` (folders created)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(results, indent=2) + "\n")
    return path


def write_figures(demo: DemoResult, out: Path) -> dict[str, str]:
    """Draw the figures into ``out``; returns figure key -> file name."""
    kin, dt = demo.kinematics, demo.dt
    files = {}

    ax = plots.plot_projection(kin, demo.training_q_des, {"actual (encoders), before learning": demo.training_run.measured},
                               title="Figure 2 analogue: hor. and vert. circles, gripper upside, 500 mm/s")
    plots.save(ax, out / "fig2_projection.png")
    files["projection"] = "fig2_projection.png"

    history = demo.table1_learning.history  # each execution's Cartesian errors, from the encoders
    errors = {label: history[i].cartesian
              for i, label in ((0, "before learning"), (1, "after 1st iteration"), (2, "after 2nd iteration")) if i < len(history)}
    ax = plots.plot_error_along_path(errors, dt, title="Figure 5 analogue: error along Table 1's circle")
    plots.save(ax, out / "fig5_error_along_circle.png")
    files["error_along_path"] = "fig5_error_along_circle.png"

    hist = demo.results["learning"]["table1"]
    ax = plots.plot_learning_curve(np.arange(len(hist["pose_mm"])), {"pose error": hist["pose_mm"], "path error": hist["path_mm"]},
                                   title="Learning Table 1's circle: error of each execution")
    plots.save(ax, out / "learning_curve.png")
    files["learning_curve"] = "learning_curve.png"

    ax = plots.plot_table2(demo.results["table2"], PAPER["table2"])
    plots.save(ax, out / "table2_feedforward.png")
    files["table2"] = "table2_feedforward.png"

    _, axes = plots.grid(len(demo.table2_errors))
    for ax, (row, _, without, with_ff) in zip(axes, demo.table2_errors):
        plots.plot_error_along_path({"without": without, "feedforward": with_ff}, dt, ax=ax, title=f"{row['path']}, {row['speed_mm_s']} mm/s")
    plots.save(axes[0], out / "table2_error_along_paths.png")
    files["table2_paths"] = "table2_error_along_paths.png"
    t3 = demo.table3
    curves = {f"{v} mm/s": values for v, values in zip(t3.figure7_speeds, t3.figure7_mm)}
    ax = plots.plot_figure7(t3.figure7_angle, curves, title="Figure 7 analogue: sensed minus measured radial position, learned feedforward")
    plots.save(ax, out / "fig7_sensed_minus_measured.png")
    files["figure7"] = "fig7_sensed_minus_measured.png"
    return files


def _force_terms_table(force_terms: dict) -> str:
    keys = [k for k in ("with_force_terms_mm", "without_force_terms_mm") if k in force_terms]
    lines = [f"{'speed [mm/s]':<34}" + "".join(f"{v:>9}" for v in force_terms["speeds_mm_s"])]
    for key in keys:
        lines.append(f"{key.replace('_', ' ').replace(' mm', ' [mm]'):<34}" + "".join(f"{v:>9.4f}" for v in force_terms[key]))
    return "\n".join(lines)


def _diagnosis(kinematics, q_des, err) -> str:
    """Which joint, which part of the path and which effect carry the errors ``err`` (PathErrors)."""
    joint = int(np.argmax(err.joint_mean))
    quarters = np.array_split(np.arange(err.pose.size), 4)
    worst = max(quarters, key=lambda idx: err.pose[idx].mean())
    where = kinematics.position(q_des[worst]).mean(axis=0)
    by_quarter = ", ".join(f"{err.pose[idx].mean() * 1e3:.3f}" for idx in quarters)
    # direction reversals of the worst joint: where Coulomb friction and stiction change sign
    speed = np.gradient(q_des[:, joint])
    reversals = np.flatnonzero(np.diff(np.sign(speed[np.abs(speed) > 1e-9])) != 0)
    near = np.zeros(err.pose.size, dtype=bool)
    moving = np.flatnonzero(np.abs(speed) > 1e-9)
    for k in moving[reversals]:
        near[max(k - 5, 0) : k + 10] = True  # 40 ms before to 80 ms after
    friction = ""
    if near.any() and (~near).any():
        friction = (
            f"; on that joint {err.joint[near, joint].mean() * 1e3:.3f} mrad within 80 ms of its {reversals.size} "
            f"direction reversals (where friction changes sign) against "
            f"{err.joint[~near, joint].mean() * 1e3:.3f} mrad elsewhere"
        )
    return (
        f"largest joint error on joint {joint + 1} ({err.joint_mean[joint] * 1e3:.3f} mrad){friction}; mean pose error "
        f"by quarter of the run {by_quarter} mm, the worst around TCP x = {where[0]:.2f} m, y = {where[1]:.2f} m, z = {where[2]:.2f} m"
    )


def _shortfalls(demo: DemoResult) -> list[str]:
    """Sentences naming each learning number that is worse than the paper's, and where it comes from."""
    results, kin, notes = demo.results, demo.kinematics, []
    for column in ("commands", "feedforward"):
        ours, paper = results["table1"][column], PAPER["table1"][column]
        for key in ("pose_mm", "path_mm"):
            if ours[key] > paper[key]:
                joints = {k: v for k, v in ours.items() if k.endswith("_mrad")}
                worst = max(joints, key=joints.get)
                notes.append(
                    f"Table 1, {column}: {key} {ours[key]:.3f} > paper {paper[key]:.3f}; largest joint error "
                    f"{worst.replace('_mrad', '')} at {joints[worst]:.3f} mrad."
                )
    for (ours, q, _, with_ff), paper in zip(demo.table2_errors, PAPER["table2"]):
        if ours["feedforward_mm"] > paper["feedforward_mm"]:
            notes.append(
                f"Table 2, {ours['path']} at {ours['speed_mm_s']} mm/s: {ours['feedforward_mm']:.3f} mm > paper "
                f"{paper['feedforward_mm']:.3f} mm; {_diagnosis(kin, q, with_ff)}."
            )
    limited = results["feedforward"]["limited"]
    notes += [f"Feedforward output limited: {note}." for note in limited]
    return notes


def write_markdown(demo: DemoResult, figures: dict[str, str], out: Path) -> Path:
    """The report tying tables and figures together, ``out/report.md``."""
    r = demo.results
    true_t1 = format_table1(r["true"]["table1"])
    lines = [
        "# pathlearn demo: Lange & Hirzinger (1994) on the simulated Manutec r3",
        "",
        f"Seed {r['seed']}{', quick mode' if r['quick'] else ''}; wall time {r['runtime_s']:.1f} s. "
        "Errors are means over each whole run, computed from the encoder readings as in the paper; "
        "the paper's values are in parentheses.",
        "",
        "## Identified model (eq. 1)",
        "",
        f"Period {r['model']['dt_s'] * 1e3:g} ms; dead times n_t = {r['model']['n_t']}, impulse-response lengths "
        f"n_g = {r['model']['n_g']}, noise std = {[round(v, 4) for v in r['model']['noise_std_mrad']]} mrad.",
        "",
        "## Table 1",
        "",
        "```",
        format_table1(r["table1"]),
        "```",
        "",
        f"![error along the circle]({figures['error_along_path']})",
        "",
        f"![learning curve]({figures['learning_curve']})",
        "",
        "## Table 2",
        "",
        f"The feedforward filter (n_w = {r['feedforward']['n_w']}) was trained on {r['feedforward']['trained_on']} only.",
        "",
        "```",
        format_table2(r["table2"]),
        "```",
        "",
        f"![Table 2]({figures['table2']})",
        "",
        f"![Table 2 paths]({figures['table2_paths']})",
        "",
        f"![Figure 2 analogue]({figures['projection']})",
        "",
        "## Table 3: verification with a compliant force/torque sensor",
        "",
        "The gripper tracks a known circular contour with small fixed irregularities in contact; the "
        "sensor's deflection (2.5 N/mm, 0.5 N m/mm) tells where the arm really is. Tests 1-5 use the "
        "feedforward with the force terms of eq. (5), tests 6-7 the original controller; the last column "
        "is the simulator's true radial error, which the paper could not measure. The simulated robot "
        "repeats its motion exactly; what differs between two runs of the same commands is measurement "
        "noise (encoders and sensor), so the contour difference of test 2 is a noise level, not the "
        "pose repeatability the paper's 0.048 mm includes.",
        "",
        "```",
        format_table3(r["table3"]),
        "```",
        "",
        f"![Figure 7 analogue]({figures['figure7']})",
        "",
        "Mean radial error in contact with and without the force terms of eq. (5), same training data:",
        "",
        "```",
        _force_terms_table(r["force_terms"]),
        "```",
        "",
        "## What the encoders do not see",
        "",
        "The same criteria from the simulator's true link-side angles (what a laser tracker would "
        "measure; the paper could not). The difference is gear deflection, which the motor encoders are "
        "blind to (paper, section 4): a static part, the gears' sag under gravity "
        f"({r['static_deflection_mm']:.3f} mm at the TCP at the start of Table 1's circle; calibration, not "
        "learning, removes it), and a dynamic part under the accelerations of the motion.",
        "",
        "```",
        true_t1,
        "",
        format_table2(r["true"]["table2"]),
        "```",
        "",
        "## Where we fall short of the paper",
        "",
    ]
    notes = _shortfalls(demo)
    if notes:
        lines += [f"- {n}" for n in notes]
        lines += ["", "The paper explains the same kind of residual (section 3): nonlinear effects that iterative "
                  "learning compensates but one linear filter per joint cannot represent, and a model learned on "
                  "one path that does not predict the reactions in other regions of the workspace."]
    else:
        lines.append("Every learning number is at or below the paper's.")
    lines += ["", "## Geometry", "", (ex.__doc__ or "").strip(), ""]
    path = out / "report.md"
    path.write_text("\n".join(lines))
    return path
