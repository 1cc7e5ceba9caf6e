import numpy as np
import pytest

from spft_drake.core.geometry import load_platform


@pytest.fixture(scope="session")
def geometry():
    return load_platform()


@pytest.fixture
def rng():
    return np.random.default_rng(20261214)
