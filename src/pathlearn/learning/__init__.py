"""Level 2 of the paper (sect. 2.2): learn the commands for one path.

``inverse_kalman`` solves eq. (2) for the command changes in O(N n_g²); ``learn_path`` iterates
it on a robot, robust to model error, and returns a :class:`LearnResult`; ``within_limits``
brings any corrected commands (e.g. feedforward output) inside a robot's limits.
"""

from .inverse_kalman import PriorChoice, choose_prior, inverse_kalman, profile_evidence
from .learn import learn_path
from .limits import within_limits
from .result import Iteration, LearnResult, Update

__all__ = [
    "Iteration",
    "LearnResult",
    "PriorChoice",
    "Update",
    "choose_prior",
    "inverse_kalman",
    "learn_path",
    "profile_evidence",
    "within_limits",
]
