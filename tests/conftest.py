import signal
import sys

import numpy as np
import pytest

import pathlearn as pl


@pytest.fixture(scope="session", autouse=True)
def ctrl_c_raises():
    """Ctrl-C as the tests send it (``_thread.interrupt_main``) raises KeyboardInterrupt only
    under Python's SIGINT handler, which a suite started in the background of a non-interactive
    shell lacks (SIGINT is ignored there): those tests would wait forever."""
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    yield
    signal.signal(signal.SIGINT, previous)


@pytest.fixture(scope="session")
def r3_kinematics():
    return pl.kinematics.manutec_r3_kinematics()


@pytest.fixture
def rng():
    return np.random.default_rng(20261213)


@pytest.fixture
def without(monkeypatch):
    """``without("pyarrow")``: those modules cannot be imported, as if they were not installed."""

    def hide(*names):
        for name in list(sys.modules):
            if any(name == n or name.startswith(n + ".") for n in names):
                monkeypatch.delitem(sys.modules, name)
        for name in names:
            monkeypatch.setitem(sys.modules, name, None)  # import raises ImportError

    return hide
