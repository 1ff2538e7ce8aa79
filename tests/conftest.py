import numpy as np
import pytest

import pathlearn as pl


@pytest.fixture(scope="session")
def r3_kinematics():
    return pl.kinematics.manutec_r3_kinematics()


@pytest.fixture
def rng():
    return np.random.default_rng(20261213)
