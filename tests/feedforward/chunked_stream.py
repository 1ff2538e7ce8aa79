"""The streaming-equals-offline check of the feedforward tests: a path fed to ``ff.stream()`` in
chunks (some samples one by one), as the hypothesis tests draw them."""

import numpy as np


def streamed(ff, w: np.ndarray, cuts, singles: int) -> np.ndarray:
    """``w`` (n, n_joints) through ``ff.stream()``: split at ``cuts``, the first ``singles`` rows
    of each piece by ``step``, the rest by ``process``, then ``flush``; the rows it returned."""
    n = w.shape[0]
    stream = ff.stream()
    out = []
    bounds = sorted({min(c, n) for c in cuts} | {0, n})
    for lo, hi in zip(bounds[:-1], bounds[1:]):
        head = min(singles, hi - lo)
        for k in range(lo, lo + head):
            row = stream.step(w[k])
            if row is not None:
                out.append(row[None])
        out.append(stream.process(w[lo + head : hi]))
    out.append(stream.flush())
    assert stream.state.count == 0  # flush ends the path
    return np.concatenate(out)
