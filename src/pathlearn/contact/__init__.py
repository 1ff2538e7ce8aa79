"""Contact forces: a known contour, a compliant wrist force/torque sensor, and section 4 of the paper.

>>> import pathlearn as pl
>>> contour = pl.contact.Contour.irregular(centre=(1.122, 0.0, 1.066), radius=0.125)
>>> contact = pl.contact.ContourContact(contour)               # paper's sensor, 6 mm preload
>>> robot = pl.sim.ManutecR3(contact=contact)                  # doctest: +SKIP
>>> q_des = pl.paths.to_joints(pl.contact.tracking_path(contact, 0.125), robot.kinematics, q0=robot.home)  # doctest: +SKIP
>>> runs = [robot.execute(q_des)]                              # doctest: +SKIP
>>> pl.contact.evaluate_tracking(runs, robot.kinematics, contact).table()  # doctest: +SKIP

- :mod:`.model`: :class:`Contour` (circle with fixed irregularities), :class:`CompliantSensor`
  (2.5 N/mm and 0.5 N m/mm with respect to the contact point, a gripper beyond it),
  :class:`ContourContact` (the set-up: contour, sensor, friction, planned preload);
- :mod:`.forces`: the tracking path, sensor wrenches, and the joint-space force signals
  ``J^T w`` of eq. (5): :func:`predicted_joint_forces` (from the plan) and
  :func:`sensed_joint_forces` (from a run);
- :mod:`.evaluation`: section 4.2's radial errors from the sensor data (Table 3, Figure 7).

The simulated robot takes the contact with ``pl.sim.ManutecR3(contact=...)``.
"""

from .evaluation import SENSOR_CUTOFF, TrackingEvaluation, TrackingTest, evaluate_tracking, sensed_deviation
from .forces import (
    ACCELERATION_WINDOW,
    contact_wrench,
    gripper_acceleration,
    gripper_wrench,
    predicted_joint_forces,
    sensed_contact_wrench,
    sensed_joint_forces,
    tracking_path,
)
from .model import ROTATIONAL_STIFFNESS, TRANSLATIONAL_STIFFNESS, CompliantSensor, Contour, ContourContact

__all__ = [
    "ACCELERATION_WINDOW",
    "ROTATIONAL_STIFFNESS",
    "SENSOR_CUTOFF",
    "TRANSLATIONAL_STIFFNESS",
    "CompliantSensor",
    "Contour",
    "ContourContact",
    "TrackingEvaluation",
    "TrackingTest",
    "contact_wrench",
    "evaluate_tracking",
    "gripper_acceleration",
    "gripper_wrench",
    "predicted_joint_forces",
    "sensed_contact_wrench",
    "sensed_deviation",
    "sensed_joint_forces",
    "tracking_path",
]
