import numpy as np
import pytest

import wbc


@pytest.fixture(scope="session")
def models():
    return wbc.jumper.load_models()


def random_stance_state(rng, speed=1.0):
    """A random stance state inside human joint ranges (toe hinge: heel up)."""
    q = np.array(
        [
            rng.uniform(0.05, 1.2),
            rng.uniform(-0.85, 0.5),
            rng.uniform(-2.3, -0.15),
            rng.uniform(-0.5, 2.0),
        ]
    )
    v = rng.normal(scale=speed, size=4)
    return q, v


@pytest.fixture
def rng():
    return np.random.default_rng(20261213)
