"""Level 3 of the paper (sect. 2.3): a linear feedforward filter that corrects untrained paths.

``Feedforward(n_w).fit(w, u_new, model=model)`` learns eq. (4) from the commands ``learn_path``
found; ``apply`` corrects a whole planned path, ``stream`` gives the online filter.
"""

from .filter import Feedforward, FeedforwardStream, StreamState

__all__ = ["Feedforward", "FeedforwardStream", "StreamState"]
