"""The paper's paths on the simulated Manutec r3: geometry of Tables 1 and 2.

The paper's robot (a Manutec r2) is smaller than the r3 whose parameters we simulate, so the
paths are placed to fit the descriptions in the r3's workspace rather than copied in
millimetres:

- *gripper downside* (Figure 6): tool axis pointing down, circles of radius 250 mm around
  ``DOWNSIDE_CENTRE``, horizontal (Table 1's path) or vertical (in the yz-plane, facing the
  robot). Of the places we tried (centres x 0.4-0.8 m, y 0-0.15 m, z 0.6-1.2 m, radii
  0.15-0.25 m), this one gives without learning the joint and Cartesian errors closest to the
  paper's Table 1 (largest ratio); the r3's longer arm moves its joints less than the r2's for
  the same Cartesian path, so our joint errors stay 2-3 times smaller than the paper's while
  the Cartesian ones match;
- *gripper upside* (Figure 1): tool axis pointing up, the first path of Table 2 a horizontal
  and then a vertical circle of 150 mm through the start point ``UPSIDE_START`` (Figure 2);
- *x = 100 ... 650 mm* (the r2's range): on the r3 four horizontal circles of 100 mm radius,
  gripper upside, at ``UPSIDE_HEIGHT``, with centres from x = 0.35 m (the TCP passes 0.25 m
  from joint 1's axis, near joint 1's speed limit at 375 mm/s) to x = 1.25 m (0.2 m short of the
  stretched arm), joined by straight moves; the rectangles (200 x 200 mm, 50 mm corner blends)
  likewise. Joint 4 never moves: the orientation is constant.
"""

from __future__ import annotations

import numpy as np

from .. import paths

#: m, centre of the downside circles (Table 1 and Table 2 rows 3-6).
DOWNSIDE_CENTRE = (0.8, 0.0, 0.8)
#: m, start point of the upside horizontal + vertical circles (Table 2 rows 1-2).
UPSIDE_START = (0.9, -0.15, 1.6)
#: m, height of the upside circles and rectangles spread along x.
UPSIDE_HEIGHT = 1.6
#: m, x of the centres of the circles and rectangles spread along x.
SPREAD_X = (0.35, 0.65, 0.95, 1.25)
#: m, radius of the downside circles, the upside circles through UPSIDE_START, the spread circles.
DOWNSIDE_RADIUS, UPSIDE_RADIUS, SPREAD_RADIUS = 0.25, 0.15, 0.1
#: m, side of the spread squares and their corner blend radius.
SQUARE, CORNER = 0.25, 0.06

#: Configurations on the branch each orientation uses (rad): elbow up, wrist flipped for upside.
Q0 = {"downside": np.radians([0.0, 20.0, 70.0, 0.0, 90.0, 0.0]), "upside": np.radians([0.0, 10.0, 60.0, 0.0, -70.0, 0.0])}

TABLE1_PATH = "hor. circle, gripper downside"
TRAINING_PATH = "hor. and vert. circles, gripper upside"


def _circles_up(speed: float) -> paths.Path:
    s = np.array(UPSIDE_START)
    r = UPSIDE_RADIUS
    horizontal = paths.circle(s + [0.0, r, 0.0], r, speed, plane="horizontal", orientation="upside", settle=0.0)
    vertical = paths.circle(s + [0.0, 0.0, r], r, speed, plane="vertical", orientation="upside")
    return paths.concatenate(horizontal, vertical, name=f"{TRAINING_PATH} at {speed * 1e3:.0f} mm/s")


def _circle_down(plane: str):
    def build(speed: float) -> paths.Path:
        return paths.circle(DOWNSIDE_CENTRE, DOWNSIDE_RADIUS, speed, plane=plane, orientation="downside")

    return build


def _spread(shape: str):
    def build(speed: float) -> paths.Path:
        pieces: list[paths.Path] = []
        for x in SPREAD_X:
            c = np.array([x, 0.0, UPSIDE_HEIGHT])
            if shape == "circle":
                piece = paths.circle(c, SPREAD_RADIUS, speed, start_angle=np.pi, orientation="upside", settle=0.0)
            else:
                piece = paths.rectangle(c, SQUARE, SQUARE, speed, corner_radius=CORNER, orientation="upside", settle=0.0)
            if pieces:
                pieces.append(paths.line(pieces[-1].position[-1], piece.position[0], speed, orientation="upside", settle=0.0))
            pieces.append(piece)
        tail = paths.line(pieces[-1].position[-1], pieces[-1].position[-1] + [0.0, 0.0, 1e-3], speed, orientation="upside")
        return paths.concatenate(*pieces, tail, name=f"horizontal {shape}s along x at {speed * 1e3:.0f} mm/s")

    return build


#: Table 2's paths: the paper's name -> (orientation, builder of a Path for a speed in m/s, speeds in mm/s)
TABLE2_PATHS = {
    TRAINING_PATH: ("upside", _circles_up, (500, 250)),
    TABLE1_PATH: ("downside", _circle_down("horizontal"), (375, 188)),
    "vert. circle, gripper downside": ("downside", _circle_down("vertical"), (375, 188)),
    "hor. circles, gripper upside, x = 100 ... 650 mm": ("upside", _spread("circle"), (375, 188)),
    "hor. rectangles, gripper upside, x = 125 ... 650 mm": ("upside", _spread("rectangle"), (375, 188)),
}


def joint_path(robot, name: str, speed_mm_s: float) -> tuple[paths.Path, np.ndarray]:
    """The Table 2 path ``name`` at ``speed_mm_s`` and its joint angles at ``robot.dt`` (rad)."""
    orientation, build, _ = TABLE2_PATHS[name]
    path = build(speed_mm_s * 1e-3)
    return path, paths.to_joints(path, robot.kinematics, q0=Q0[orientation], limits=robot.limits)
