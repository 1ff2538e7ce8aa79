"""The set-up of section 4 on the simulated Manutec r3 (Table 3, Figure 7): noise levels, speeds,
the seven tests, and the training paths in contact.

The contact robot has the free-motion robot's parameters, with the gripper pressing with the
compliant wrist sensor against an irregular disc (:meth:`pathlearn.contact.Contour.irregular`,
radius 125 mm, its axis through the TCP at ``robot.home``, 6 mm planned preload), and small noise
so that a repeated test is not a copy: encoder noise of :data:`ENCODER_NOISE` counts (link side,
added before the reported angle is quantized) and white sensor noise of :data:`FORCE_NOISE` N and
:data:`TORQUE_NOISE` N m per component (a strain-gauge wrist sensor's resolution; up to 20 um and
10 um of sensed deviation per sample before the evaluation's 10 Hz low-pass). Both corrupt what is
recorded, not the motion: the simulator's servo reads its own noise-free encoder and has no
repeatability error, so two runs of the same commands move identically and differ only in what
the encoders and the sensor report.
"""

from __future__ import annotations

import numpy as np

from .. import paths
from ..contact import ContourContact, tracking_path

#: Standard deviation of the encoder noise, in encoder counts (link side: ``ENCODER_NOISE * resolution``).
ENCODER_NOISE = 0.3
#: N and N m, standard deviation of the sensor's white noise on each force and torque component.
FORCE_NOISE, TORQUE_NOISE = 0.05, 0.005
#: m, largest change of the training paths' preload from the planned 6 mm.
PRELOAD_VARIATION = 0.003
#: mm/s, speeds of the training paths.
TRAINING_SPEEDS = (150, 300)
#: Table 3: (test, speed mm/s, controller).
TESTS = (
    (1, 31, "feedforward"),
    (2, 31, "feedforward"),
    (3, 125, "feedforward"),
    (4, 250, "feedforward"),
    (5, 375, "feedforward"),
    (6, 31, "original"),
    (7, 125, "original"),
)
#: Tests drawn in Figure 7 (31, 125 and 375 mm/s with the feedforward).
FIGURE7_TESTS = (1, 3, 5)
#: Speeds (mm/s) of the comparison with and without the force terms.
FORCE_TERM_SPEEDS = (31, 125, 250, 375)
#: Taps of the feedforward filter: position (the paper's 7) and force.
N_W, N_F = 7, 7
#: Seed of the contour's irregularities: one contour for every run and every seed.
CONTOUR_SEED = 0
#: m, radius of the irregular disc.
CONTOUR_RADIUS = 0.125


def training_path(contact: ContourContact, speed: float, *, variation: float = PRELOAD_VARIATION) -> paths.Path:
    """One turn along the contour at ``speed`` m/s with a smoothly varying preload.

    :func:`pathlearn.contact.tracking_path` with the TCP moved radially so that the preload is
    ``contact.preload + variation * m(s)`` with ``m(s)`` proportional to
    ``sin²(pi s) (sin 6 pi s + 0.5 sin(14 pi s + 1))`` along the fraction ``s`` of the path's
    length, scaled to ``max |m| = 1``: three and seven periods per turn, fading in and out so that
    the path starts and ends like the tracking path.
    """
    base = tracking_path(contact, speed)
    p = np.array(base.position)
    contour = contact.contour
    theta = contour.angle(p)
    s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(p, axis=0), axis=1))])
    s /= s[-1]
    m = np.sin(np.pi * s) ** 2 * (np.sin(6 * np.pi * s) + 0.5 * np.sin(14 * np.pi * s + 1.0))
    m /= np.abs(m).max()
    radial = np.column_stack([np.cos(theta), np.sin(theta), np.zeros_like(theta)])
    p -= (contour.sign * variation * m)[:, None] * radial  # more preload: further into the contour
    return paths.sampled(p, dt=base.dt, orientation=base.rotation[0], name=f"contour, varying preload, at {speed * 1e3:.0f} mm/s")
