import numpy as np
import pytest

import icubkin


@pytest.fixture(scope="session")
def robot():
    return icubkin.icub()


@pytest.fixture(scope="session")
def webots():
    return icubkin.icub(frame="webots")


@pytest.fixture(scope="session")
def rng():
    return np.random.default_rng(12345)
