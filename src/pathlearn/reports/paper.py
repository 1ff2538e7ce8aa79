"""The paper's published results (Lange & Hirzinger 1994, Tables 1-3), in the demo's JSON layout."""

from typing import Any

#: Table 1, horizontal circle at 375 mm/s, gripper downside: mean errors, mrad and mm.
TABLE1 = {
    "without": {
        "joint1_mrad": 38.736,
        "joint2_mrad": 50.270,
        "joint3_mrad": 61.572,
        "joint4_mrad": 0.604,
        "joint5_mrad": 18.171,
        "joint6_mrad": 43.050,
        "pose_mm": 23.091,
        "path_mm": 2.107,
        "trailing_mm": 22.994,
    },
    "commands": {
        "joint1_mrad": 0.109,
        "joint2_mrad": 0.054,
        "joint3_mrad": 0.075,
        "joint4_mrad": 0.103,
        "joint5_mrad": 0.093,
        "joint6_mrad": 0.252,
        "pose_mm": 0.069,
        "path_mm": 0.046,
        "trailing_mm": 0.051,
    },
    "feedforward": {
        "joint1_mrad": 0.250,
        "joint2_mrad": 0.215,
        "joint3_mrad": 0.242,
        "joint4_mrad": 0.767,
        "joint5_mrad": 0.364,
        "joint6_mrad": 0.669,
        "pose_mm": 0.216,
        "path_mm": 0.114,
        "trailing_mm": 0.183,
    },
}

#: Table 2, Cartesian pose error without and with the learned feedforward, mm.
TABLE2 = [
    {"path": "hor. and vert. circles, gripper upside", "speed_mm_s": 500, "without_mm": 39.900, "feedforward_mm": 0.187},
    {"path": "hor. and vert. circles, gripper upside", "speed_mm_s": 250, "without_mm": 21.523, "feedforward_mm": 0.130},
    {"path": "hor. circle, gripper downside", "speed_mm_s": 375, "without_mm": 23.091, "feedforward_mm": 0.216},
    {"path": "hor. circle, gripper downside", "speed_mm_s": 188, "without_mm": 13.546, "feedforward_mm": 0.134},
    {"path": "vert. circle, gripper downside", "speed_mm_s": 375, "without_mm": 24.053, "feedforward_mm": 0.182},
    {"path": "vert. circle, gripper downside", "speed_mm_s": 188, "without_mm": 14.126, "feedforward_mm": 0.121},
    {"path": "hor. circles, gripper upside, x = 100 ... 650 mm", "speed_mm_s": 375, "without_mm": 32.074, "feedforward_mm": 0.160},
    {"path": "hor. circles, gripper upside, x = 100 ... 650 mm", "speed_mm_s": 188, "without_mm": 16.709, "feedforward_mm": 0.123},
    {"path": "hor. rectangles, gripper upside, x = 125 ... 650 mm", "speed_mm_s": 375, "without_mm": 27.221, "feedforward_mm": 0.185},
    {"path": "hor. rectangles, gripper upside, x = 125 ... 650 mm", "speed_mm_s": 188, "without_mm": 16.218, "feedforward_mm": 0.155},
]

#: Table 3, mean radial path error along a known contour in contact, mm.
TABLE3 = [
    {"test": 1, "speed_mm_s": 31, "controller": "feedforward", "measured_mm": 0.036, "contour_difference_mm": None, "sensed_total_mm": None},
    {"test": 2, "speed_mm_s": 31, "controller": "feedforward", "measured_mm": 0.037, "contour_difference_mm": 0.048, "sensed_total_mm": 0.046},
    {"test": 3, "speed_mm_s": 125, "controller": "feedforward", "measured_mm": 0.129, "contour_difference_mm": 0.091, "sensed_total_mm": 0.173},
    {"test": 4, "speed_mm_s": 250, "controller": "feedforward", "measured_mm": 0.078, "contour_difference_mm": 0.126, "sensed_total_mm": 0.138},
    {"test": 5, "speed_mm_s": 375, "controller": "feedforward", "measured_mm": 0.110, "contour_difference_mm": 0.156, "sensed_total_mm": 0.161},
    {"test": 6, "speed_mm_s": 31, "controller": "original", "measured_mm": 0.217, "contour_difference_mm": 0.067, "sensed_total_mm": 0.263},
    {"test": 7, "speed_mm_s": 125, "controller": "original", "measured_mm": 0.810, "contour_difference_mm": 0.179, "sensed_total_mm": 0.959},
]

PAPER: dict[str, Any] = {"table1": TABLE1, "table2": TABLE2, "table3": TABLE3}
