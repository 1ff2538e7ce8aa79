"""The demo's JSON is a contract that other programs read: its keys, nesting, types and list
lengths, as written by the demo on 2026-12-16 (``pathlearn demo --quick --seed 0`` and the full
demo; ``beyond_the_paper`` added with issue 11, ``true_accuracy`` with issue 12, its ``calibration`` later). Keys may be added; renaming or removing one, or
changing a type, fails here."""

import copy
from dataclasses import dataclass

import pytest

FLOAT, INT, STR, BOOL = float, int, str, bool
OPT_FLOAT = (float, type(None))


@dataclass(frozen=True)
class ListOf:
    item: object
    length: int | None = None  # None: any length


CRITERIA = {f"joint{j}_mrad": FLOAT for j in range(1, 7)} | {"pose_mm": FLOAT, "path_mm": FLOAT, "trailing_mm": FLOAT}
TABLE1 = {"without": CRITERIA, "commands": CRITERIA, "feedforward": CRITERIA}
TABLE2 = ListOf({"path": STR, "speed_mm_s": INT, "without_mm": FLOAT, "feedforward_mm": FLOAT}, 10)
TABLE3_ROW = {"test": INT, "speed_mm_s": INT, "controller": STR, "measured_mm": FLOAT, "contour_difference_mm": OPT_FLOAT, "sensed_total_mm": FLOAT}
HISTORY = {"pose_mm": ListOf(FLOAT), "path_mm": ListOf(FLOAT), "accepted": ListOf(BOOL), "best_iteration": INT, "stop_reason": STR}
SIX = ListOf(FLOAT, 6)
FOUR = ListOf(FLOAT, 4)

SCHEMA = {
    "table1": TABLE1,
    "table2": TABLE2,
    "true": {"table1": TABLE1, "table2": TABLE2},
    "static_deflection_mm": FLOAT,
    "table3": ListOf(TABLE3_ROW | {"true_mm": FLOAT}, 7),
    "force_terms": {
        "speeds_mm_s": ListOf(INT, 4),
        "with_force_terms_mm": FOUR,
        "with_force_terms_true_mm": FOUR,
        "with_force_terms_pose_mm": FOUR,
        "without_force_terms_mm": FOUR,
        "without_force_terms_true_mm": FOUR,
        "without_force_terms_pose_mm": FOUR,
        "mean_with_mm": FLOAT,
        "mean_without_mm": FLOAT,
        "relative_change": FLOAT,
        "largest_force_correction_urad": SIX,
        "repeatability_mm": FLOAT,
    },
    "paper": {"table1": TABLE1, "table2": TABLE2, "table3": ListOf(TABLE3_ROW | {"sensed_total_mm": OPT_FLOAT}, 7)},
    "model": {"dt_s": FLOAT, "n_t": ListOf(INT, 6), "n_g": ListOf(INT, 6), "noise_std_mrad": SIX},
    "learning": {"table1": HISTORY, "training_path": HISTORY},
    "feedforward": {"n_w": INT, "trained_on": STR, "limited": ListOf(STR)},
    "contact": {
        "setup": {
            "contour": {
                "centre_m": ListOf(FLOAT, 3),
                "radius_m": FLOAT,
                "irregularity_seed": INT,
                "preload_m": FLOAT,
                "path_radius_m": FLOAT,
                "friction": FLOAT,
            },
            "noise": {"encoder_counts": FLOAT, "force_N": FLOAT, "torque_N_m": FLOAT},
            "training": {"paths": ListOf(STR, 2), "iterations": INT, "pose_mm": ListOf(ListOf(FLOAT), 2), "best_iteration": ListOf(INT, 2)},
            "feedforward": {"n_w": INT, "n_f": INT, "force_prior_std_rad_per_N_m": FLOAT, "r_f_urad_per_N_m": ListOf(ListOf(FLOAT, 7), 6)},
            "limited": ListOf(STR),
        },
        "figure7": {
            "tests": ListOf(INT, 3),
            "speeds_mm_s": ListOf(INT, 3),
            "mean_mm": ListOf(FLOAT, 3),
            "min_mm": ListOf(FLOAT, 3),
            "max_mm": ListOf(FLOAT, 3),
        },
    },
    "seed": INT,
    "quick": BOOL,
    "runtime_s": FLOAT,
    "beyond_the_paper": {
        "feedforward": {"n_w": INT, "prior": STR, "n_r": INT, "direction": STR, "prior_runs": STR, "trained_on": STR},
        # Table 1's circle, then the ten rows of Table 2
        "paper_paths": ListOf({"table": STR, "path": STR, "speed_mm_s": INT, "eq4_mm": FLOAT, "ours_mm": FLOAT, "paper_mm": FLOAT}, 11),
        "test_paths": ListOf({"path": STR, "speed_mm_s": INT, "payload_kg": FLOAT, "without_mm": FLOAT, "eq4_mm": FLOAT, "ours_mm": FLOAT}, 10),
        "limited": ListOf(STR),
    },
    "true_accuracy": {
        "tracker": {"rate": FLOAT, "latency": FLOAT, "noise_std": FLOAT, "clock_offset": FLOAT, "clock_drift": FLOAT},
        "table1": {
            "path": STR,
            "speed_mm_s": INT,
            "encoder_learned": {"true_mm": FLOAT, "encoders_mm": FLOAT},
            "tracker_learned": {"true_mm": FLOAT, "encoders_mm": FLOAT, "sensed_mm": FLOAT, "iterations": INT, "clock_offset_s": FLOAT, "clock_drift": FLOAT},
        },
        "training": {"path": STR, "true_mm": ListOf(FLOAT)},
        "calibration": {"rests": INT, "duration_s": FLOAT, "deflection_mm": {"mean": FLOAT, "max": FLOAT}},
        "table2": ListOf(
            {"path": STR, "speed_mm_s": INT, "encoder_trained_true_mm": FLOAT, "tracker_trained_true_mm": FLOAT, "tracker_trained_encoders_mm": FLOAT}, 10
        ),
        "limited": ListOf(STR),
    },
}


def mismatches(value, schema, where="$") -> list[str]:
    """Where ``value`` departs from ``schema`` (dicts need at least the schema's keys)."""
    if isinstance(schema, dict):
        if not isinstance(value, dict):
            return [f"{where}: expected an object, got {type(value).__name__}"]
        out = [f"{where}.{key}: missing" for key in schema if key not in value]
        return out + [m for key in schema if key in value for m in mismatches(value[key], schema[key], f"{where}.{key}")]
    if isinstance(schema, ListOf):
        if not isinstance(value, list):
            return [f"{where}: expected a list, got {type(value).__name__}"]
        out = [] if schema.length in (None, len(value)) else [f"{where}: expected {schema.length} items, got {len(value)}"]
        return out + [m for i, v in enumerate(value) for m in mismatches(v, schema.item, f"{where}[{i}]")]
    kinds = schema if isinstance(schema, tuple) else (schema,)
    if isinstance(value, bool) and bool not in kinds:  # a bool is an int to isinstance, not to the contract
        return [f"{where}: expected {schema}, got bool"]
    return [] if isinstance(value, kinds) else [f"{where}: expected {schema}, got {type(value).__name__}"]


def test_the_demo_writes_the_layout(quick_demo):
    assert mismatches(quick_demo.json, SCHEMA) == []
    assert quick_demo.json["table3"][0]["contour_difference_mm"] is None  # test 1 is the reference


@pytest.mark.parametrize(
    "change, message",
    [
        (lambda r: r["table1"]["commands"].pop("path_mm"), "$.table1.commands.path_mm: missing"),
        (lambda r: r["force_terms"].update(relative_change="-3 %"), "$.force_terms.relative_change: expected <class 'float'>, got str"),
        (lambda r: r["table2"].pop(), "$.table2: expected 10 items, got 9"),
        (lambda r: r.update(quick=1), "$.quick: expected <class 'bool'>, got int"),
        (lambda r: r["model"].update(n_t=[True] * 6), "$.model.n_t[0]: expected <class 'int'>, got bool"),
        (lambda r: r["beyond_the_paper"]["test_paths"][7].pop("ours_mm"), "$.beyond_the_paper.test_paths[7].ours_mm: missing"),
    ],
)
def test_a_broken_contract_is_caught(quick_demo, change, message):
    broken = copy.deepcopy(quick_demo.json)
    change(broken)
    assert message in mismatches(broken, SCHEMA)
