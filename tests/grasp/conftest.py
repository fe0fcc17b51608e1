import numpy as np
import pytest
import warp as wp


@pytest.fixture(scope="session", autouse=True)
def _warp():
    wp.config.quiet = True
    wp.init()


def random_contacts(rng: np.random.Generator, ngrasp: int, ncontact: int):
    """Random contacts on a unit sphere with inward normals (positions, normals)."""
    v = rng.normal(size=(ngrasp, ncontact, 3))
    v /= np.linalg.norm(v, axis=-1, keepdims=True)
    return v.astype(np.float32), (-v).astype(np.float32)


@pytest.fixture(scope="session")
def leap():
    from factory.hands import load_hand

    return load_hand("leap")
