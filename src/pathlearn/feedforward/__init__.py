"""Level 3 of the paper: a linear feedforward filter that corrects untrained paths (sect. 2.3),
optionally reacting to predicted contact forces (sect. 4.1).

``Feedforward(n_w).fit(w, u_new, model=model)`` learns eq. (4) from the commands ``learn_path``
found; ``Feedforward(n_w, n_f).fit(w, u_new, model=model, forces=f_hat)`` learns eq. (5) with
the predicted joint-space contact forces (``pathlearn.contact.predicted_joint_forces``).
``Feedforward(n_w, static="gravity").fit(w, u_new, model=model, kinematics=robot.kinematics)``
adds a static term of the planned pose, the deflection of elastic gears under gravity, for
commands learned from an external sensor that sees it. ``apply`` corrects a whole planned path,
``stream`` gives the online filter.
"""

from .filter import DIRECTIONS, FORMAT_VERSION, PRIORS, STATICS, Feedforward, FeedforwardStream, StreamState, model_bandwidth, preview_inverse

__all__ = ["DIRECTIONS", "FORMAT_VERSION", "PRIORS", "STATICS", "Feedforward", "FeedforwardStream", "StreamState", "model_bandwidth", "preview_inverse"]
