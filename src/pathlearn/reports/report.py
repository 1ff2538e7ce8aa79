"""The demo's Markdown report: tables, figures and the analysis, from its typed results."""

from __future__ import annotations

from pathlib import Path

from . import experiments as ex
from .figures import FIGURES
from .paper import PAPER
from .results import DemoResult, Diagnosis, ForceTerms
from .tables import format_beyond_paper, format_beyond_suite, format_table1, format_table2, format_table3, format_true_accuracy

#: File name of the report in the output folder.
REPORT = "report.md"


def _force_terms_table(force_terms: ForceTerms) -> str:
    lines = [f"{'speed [mm/s]':<34}" + "".join(f"{v:>9}" for v in force_terms.speeds_mm_s)]
    for label, tests in (("with force terms [mm]", force_terms.with_terms), ("without force terms [mm]", force_terms.without_terms)):
        lines.append(f"{label:<34}" + "".join(f"{t.measured_mm:>9.4f}" for t in tests))
    return "\n".join(lines)


def _diagnosis_text(d: Diagnosis) -> str:
    """The sentence of :func:`pathlearn.reports.analysis.diagnose`'s findings."""
    friction = ""
    if d.near_reversals_rad is not None and d.elsewhere_rad is not None:
        friction = (
            f"; on that joint {d.near_reversals_rad * 1e3:.3f} mrad within 80 ms of its {d.reversals} "
            f"direction reversals (where friction changes sign) against {d.elsewhere_rad * 1e3:.3f} mrad elsewhere"
        )
    by_quarter = ", ".join(f"{v * 1e3:.3f}" for v in d.quarter_pose_m)
    x, y, z = d.worst_quarter_tcp_m
    return (
        f"largest joint error on joint {d.joint + 1} ({d.joint_mean_rad * 1e3:.3f} mrad){friction}; mean pose error "
        f"by quarter of the run {by_quarter} mm, the worst around TCP x = {x:.2f} m, y = {y:.2f} m, z = {z:.2f} m"
    )


def _shortfalls(demo: DemoResult) -> list[str]:
    """Sentences naming each learning number that is worse than the paper's, and where it comes from."""
    notes = []
    table1 = demo.table1.table()
    for column in ("commands", "feedforward"):
        ours, paper = table1[column], PAPER["table1"][column]
        for key in ("pose_mm", "path_mm"):
            if ours[key] > paper[key]:
                joints = {k: v for k, v in ours.items() if k.endswith("_mrad")}
                worst = max(joints, key=lambda k: joints[k])
                notes.append(
                    f"Table 1, {column}: {key} {ours[key]:.3f} > paper {paper[key]:.3f}; largest joint error "
                    f"{worst.replace('_mrad', '')} at {joints[worst]:.3f} mrad."
                )
    for row, paper in zip(demo.table2, PAPER["table2"]):
        ours = row.table()
        if ours["feedforward_mm"] > paper["feedforward_mm"]:
            notes.append(
                f"Table 2, {row.path} at {row.speed_mm_s} mm/s: {ours['feedforward_mm']:.3f} mm > paper "
                f"{paper['feedforward_mm']:.3f} mm; {_diagnosis_text(row.diagnosis)}."
            )
    notes += [f"Feedforward output limited: {note}." for note in demo.limited]
    return notes


def _beyond_the_paper(demo: DemoResult) -> list[str]:
    """The report's section "Beyond the paper": what ours is, its two tables and its figure."""
    beyond, ours = demo.beyond_the_paper.table(), demo.beyond_the_paper.feedforward
    n_test = len(beyond["test_paths"])
    return [
        "## Beyond the paper",
        "",
        'Not in the paper: the project\'s general feedforward ("ours", opt-in: '
        f'`pl.Feedforward(n_w={ours.n_w}, prior="{ours.prior}", n_r={ours.n_r}, direction="{ours.direction}")`, fitted with `prior_runs=` '
        "the identification run) "
        f"next to eq. (4), both trained on the same one path ({demo.training.name} at {demo.training.speed_mm_s} mm/s). "
        "Ours centres the prior of the filter's coefficients on the identified model's preview inverse instead of zero (what one "
        "training path leaves undetermined comes from the model of eq. 1), adds transient reversal taps on each joint's direction of "
        "motion, held through its stops (the friction that changes sign when a joint reverses direction; their correction dies out "
        "after the reversal), and fits "
        "the joints the training path does not move (joint 4 here) to the identification run, which moves every joint. "
        "Every figure below comes from this run.",
        "",
        "On the paper's paths (eq. 4 as in Tables 1 and 2; in parentheses the paper's figure with its feedforward):",
        "",
        "```",
        format_beyond_paper(beyond["paper_paths"]),
        "```",
        "",
        f"On the {n_test} test paths of the suite in `pathlearn.reports.generalization` (other shapes, speeds and workspace "
        "regions, a moving wrist, payloads of 5 and 25 kg on a robot trained with 15 kg; each planned within 40 % of every "
        "joint's speed and acceleration limit), each run on a fresh robot of its own seed. Learning each of these paths "
        "itself, the validation paths and the ablation of ours are in the benchmark "
        "(`PYTHONPATH=src python benchmarks/bench_generalization.py`), not in the demo.",
        "",
        "```",
        format_beyond_suite(beyond["test_paths"]),
        "```",
        "",
        f"![Beyond the paper]({FIGURES['beyond_the_paper']})",
        "",
    ]


def _true_accuracy(demo: DemoResult) -> list[str]:
    """The report's section "True accuracy": learning from a simulated laser tracker, in true errors."""
    truth = demo.true_accuracy.table()
    t1, tracker, cal = truth["table1"], truth["tracker"], truth["calibration"]
    ff = demo.true_accuracy.feedforward
    learned, encoder = t1["tracker_learned"], t1["encoder_learned"]
    return [
        "## True accuracy: learning from a laser tracker",
        "",
        "The paper's outlook (section 4): the real error \"may be learned except for the stochastic noise, provided that the real "
        'control error can be sensed. This sensing setup can be removed after learning." A simulated laser tracker '
        f"(`pl.sim.LaserTracker`: {tracker['rate']:g} Hz, {tracker['noise_std'] * 1e6:g} um noise per axis, "
        f"{tracker['latency'] * 1e3:g} ms latency, its own clock {tracker['clock_offset']:g} s ahead and "
        f"{tracker['clock_drift'] * 1e6:g} ppm fast) measures the tool; `pl.learn_path(..., sensor=tracker)` aligns each "
        "measurement to the run's clock from the motion itself and learns the error it sees. Every figure here is a true one "
        "(link side), the encoders' in parentheses.",
        "",
        f"- Table 1's circle, {t1['speed_mm_s']} mm/s: encoder-learned commands {encoder['true_mm']:.3f} mm true "
        f"({encoder['encoders_mm']:.3f} mm at the encoders); tracker-learned {learned['true_mm']:.3f} mm true "
        f"({learned['encoders_mm']:.3f} mm at the encoders, which now read the gear deflection the commands compensate), after "
        f"{learned['iterations']} iterations; the clock found: offset {learned['clock_offset_s']:.6f} s, drift "
        f"{learned['clock_drift'] * 1e6:.1f} ppm.",
        f"- The training path ({truth['training']['path']}) learned from the tracker: {truth['training']['true_mm'][0]:.3f} -> "
        f"{truth['training']['true_mm'][demo.true_accuracy.training.learned.best_iteration]:.3f} mm true (its best run).",
        f"- A static calibration with the same tracker: the robot rests at {cal['rests']} random poses "
        f"(`pl.sensing.calibration_poses`, `calibration_motion`; {cal['duration_s']:.0f} s), where the encoder TCP and the "
        f"tracker's differ by the gears' deflection alone ({cal['deflection_mm']['mean']:.3f} mm on average, up to "
        f"{cal['deflection_mm']['max']:.3f} mm; `pl.sensing.static_deflection`).",
        "",
        f'Ours for sensor-learned commands (`pl.Feedforward(n_w={ff.n_w}, prior="{ff.prior}", n_r={ff.n_r}, direction="{ff.direction}")`: '
        "fewer taps than for the encoders' commands, which carry no tracker noise; chosen on the validation paths in true errors by "
        "`benchmarks/bench_static.py --validation`) "
        'with its static term (the gears\' deflection under gravity as a function of the planned pose, `Feedforward(static="auto")`) '
        "is fitted to the training path, the calibration its static term's prior (`fit(..., deflection=)`: one path alone "
        "determines the deflection near its own poses only); then the tracker is removed and Table 2's paths run with the "
        "feedforward alone (the paper's feedforward, eq. 4 trained on encoder-learned commands, beside):",
        "",
        "```",
        format_true_accuracy(truth),
        "```",
        "",
        f"![True accuracy]({FIGURES['true_accuracy']})",
        "",
        f"![Static calibration]({FIGURES['static_calibration']})",
        "",
    ]


def write_markdown(demo: DemoResult, out: Path, runtime_s: float) -> Path:
    """The report tying tables and figures together, ``out/``:data:`REPORT`; ``runtime_s`` (s) is the
    wall time of the whole demo."""
    model, figures = demo.model, FIGURES
    lines = [
        "# pathlearn demo: Lange & Hirzinger (1994) on the simulated Manutec r3",
        "",
        f"Seed {demo.seed}{', quick mode' if demo.quick else ''}; wall time {runtime_s:.1f} s. "
        "Errors are means over each whole run, computed from the encoder readings as in the paper; "
        "the paper's values are in parentheses.",
        "",
        "## Identified model (eq. 1)",
        "",
        f"Period {model.dt * 1e3:g} ms; dead times n_t = {[int(v) for v in model.n_t]}, impulse-response lengths "
        f"n_g = {[int(v) for v in model.n_g]}, noise std = {[round(float(v) * 1e3, 4) for v in model.noise_std]} mrad.",
        "",
        "## Table 1",
        "",
        "```",
        format_table1(demo.table1.table()),
        "```",
        "",
        f"![error along the circle]({figures['error_along_path']})",
        "",
        f"![learning curve]({figures['learning_curve']})",
        "",
        "## Table 2",
        "",
        f"The feedforward filter (n_w = {demo.feedforward.n_w}) was trained on {demo.training.name} at {demo.training.speed_mm_s} mm/s only.",
        "",
        "```",
        format_table2([row.table() for row in demo.table2]),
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
        format_table3(demo.table3.table()),
        "```",
        "",
        f"![Figure 7 analogue]({figures['figure7']})",
        "",
        "Mean radial error in contact with and without the force terms of eq. (5), same training data:",
        "",
        "```",
        _force_terms_table(demo.table3.force_terms),
        "```",
        "",
        *_beyond_the_paper(demo),
        "## What the encoders do not see",
        "",
        "The same criteria from the simulator's true link-side angles (what a laser tracker would "
        "measure; the paper could not). The difference is gear deflection, which the motor encoders are "
        "blind to (paper, section 4): a static part, the gears' sag under gravity "
        f"({demo.table1.static_deflection_m * 1e3:.3f} mm at the TCP at the start of Table 1's circle; calibration, not "
        "learning, removes it), and a dynamic part under the accelerations of the motion.",
        "",
        "```",
        format_table1(demo.table1.table(true=True)),
        "",
        format_table2([row.table(true=True) for row in demo.table2]),
        "```",
        "",
        *_true_accuracy(demo),
        "## Where we fall short of the paper",
        "",
    ]
    notes = _shortfalls(demo)
    if notes:
        lines += [f"- {n}" for n in notes]
        lines += [
            "",
            "The paper explains the same kind of residual (section 3): nonlinear effects that iterative "
            "learning compensates but one linear filter per joint cannot represent, and a model learned on "
            "one path that does not predict the reactions in other regions of the workspace.",
        ]
    else:
        lines.append("Every learning number is at or below the paper's.")
    lines += ["", "## Geometry", "", (ex.__doc__ or "").strip(), ""]
    path = Path(out) / REPORT
    path.write_text("\n".join(lines))
    return path
