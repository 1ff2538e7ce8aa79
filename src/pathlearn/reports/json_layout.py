"""The demo's JSON: every number of a :class:`~pathlearn.reports.results.DemoResult` in one document.

The layout is a contract that other programs read (tests/reports/test_json_layout.py holds its
schema): keys may be added, never renamed or removed. Errors are in the paper's units (mm, mrad).
"""

from __future__ import annotations

import json
from pathlib import Path

from ..learning import LearnResult
from .contact_setup import CONTOUR_SEED, FIGURE7_TESTS
from .paper import PAPER
from .results import DemoResult, Diagnosis, Table3Result


def demo_json(demo: DemoResult, runtime_s: float) -> dict:
    """The JSON document of ``demo``; ``runtime_s`` (s) is the wall time of the whole demo."""
    t3 = demo.table3
    model = demo.model
    return {
        "table1": demo.table1.table(),
        "table2": [row.table() for row in demo.table2],
        "true": {"table1": demo.table1.table(true=True), "table2": [row.table(true=True) for row in demo.table2]},
        # gear deflection under gravity at rest at the start of Table 1's circle (encoders cannot see it)
        "static_deflection_mm": demo.table1.static_deflection_m * 1e3,
        "table3": t3.table(),
        "force_terms": t3.force_terms.table(),
        "paper": PAPER,
        "model": {
            "dt_s": model.dt,
            "n_t": [int(v) for v in model.n_t],
            "n_g": [int(v) for v in model.n_g],
            "noise_std_mrad": [float(v) * 1e3 for v in model.noise_std],
        },
        "learning": {"table1": _history(demo.table1.learning.learned), "training_path": _history(demo.training.learned)},
        "feedforward": {
            "n_w": demo.feedforward.n_w,
            "trained_on": f"{demo.training.name} at {demo.training.speed_mm_s} mm/s",
            "limited": list(demo.limited),
        },
        "contact": {"setup": _contact_setup(t3), "figure7": _figure7(t3)},
        "seed": demo.seed,
        "quick": demo.quick,
        "runtime_s": runtime_s,
        "diagnosis": {"table2": [{"path": row.path, "speed_mm_s": row.speed_mm_s, **_diagnosis(row.diagnosis)} for row in demo.table2]},
        "beyond_the_paper": _beyond_the_paper(demo),
        "true_accuracy": demo.true_accuracy.table(),
    }


def write_json(document: dict, path) -> Path:
    """Write ``document`` as indented JSON to ``path`` (its folder must exist)."""
    path = Path(path)
    path.write_text(json.dumps(document, indent=2) + "\n")
    return path


def _history(learned: LearnResult) -> dict:
    """Per execution: pose and path error [mm] (encoders) and whether it became the best."""
    return {
        "pose_mm": [e.pose_mean * 1e3 for e in learned.cartesian],
        "path_mm": [e.path_mean * 1e3 for e in learned.cartesian],
        "accepted": [bool(it.accepted) for it in learned.history],
        "best_iteration": int(learned.best_iteration),
        "stop_reason": learned.stop_reason,
    }


def _beyond_the_paper(demo: DemoResult) -> dict:
    """Ours, its settings and its rows (encoders, mm): the paper's paths and the suite's test paths."""
    ours = demo.beyond_the_paper.feedforward
    return {
        "feedforward": {
            "n_w": ours.n_w,
            "prior": ours.prior,
            "n_r": ours.n_r,
            "direction": ours.direction,
            "prior_runs": "the identification run",
            "trained_on": f"{demo.training.name} at {demo.training.speed_mm_s} mm/s",
        },
        **demo.beyond_the_paper.table(),
    }


def _contact_setup(t3: Table3Result) -> dict:
    contact, ff = t3.contact, t3.feedforward
    return {
        "contour": {
            "centre_m": contact.contour.centre.tolist(),
            "radius_m": contact.contour.radius,
            "irregularity_seed": CONTOUR_SEED,
            "preload_m": contact.preload,
            "path_radius_m": contact.path_radius,
            "friction": contact.friction,
        },
        "noise": {"encoder_counts": t3.noise.encoder_counts, "force_N": t3.noise.force_N, "torque_N_m": t3.noise.torque_N_m},
        "training": {
            "paths": [f"{t.name}, at {t.speed_mm_s} mm/s" for t in t3.training],
            "iterations": t3.iterations,
            "pose_mm": [[e.pose_mean * 1e3 for e in t.learned.cartesian] for t in t3.training],
            "best_iteration": [int(t.learned.best_iteration) for t in t3.training],
        },
        "feedforward": {
            "n_w": ff.n_w,
            "n_f": ff.n_f,
            "force_prior_std_rad_per_N_m": ff.force_prior_std,
            "r_f_urad_per_N_m": (ff.r_f_ * 1e6).tolist(),
        },
        "limited": list(t3.limited),
    }


def _figure7(t3: Table3Result) -> dict:
    fig7 = t3.figure7_mm
    return {
        "tests": list(FIGURE7_TESTS),
        "speeds_mm_s": list(t3.figure7_speeds),
        "mean_mm": fig7.mean(axis=1).tolist(),
        "min_mm": fig7.min(axis=1).tolist(),
        "max_mm": fig7.max(axis=1).tolist(),
    }


def _diagnosis(d: Diagnosis) -> dict:
    def mrad(v):
        return None if v is None else v * 1e3

    return {
        "joint": d.joint + 1,
        "joint_mean_mrad": d.joint_mean_rad * 1e3,
        "reversals": d.reversals,
        "near_reversals_mrad": mrad(d.near_reversals_rad),
        "elsewhere_mrad": mrad(d.elsewhere_rad),
        "pose_by_quarter_mm": [v * 1e3 for v in d.quarter_pose_m],
        "worst_quarter_tcp_m": list(d.worst_quarter_tcp_m),
    }
