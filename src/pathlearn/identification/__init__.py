"""Level 1 of the paper (sect. 2.1): identify a coarse linear model of every joint.

``training_motion`` builds the experiment (slow motion plus stochastic excitation), ``identify``
estimates eq. (1) per joint with a recursive Kalman filter and returns :class:`JointModels`;
``refine`` re-estimates joints from executions of one path (the runs of learning).
"""

from .identify import identify
from .model import JointModels, Selection
from .motion import training_motion
from .refine import refine

__all__ = ["JointModels", "Selection", "identify", "refine", "training_motion"]
