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


def grasp_matrices(pos: np.ndarray, normal: np.ndarray, device: str = "cpu"):
    """(B, 6, 3m) grasp matrices of contacts about the origin with unit torque length.

    Filled with NaN first, so an entry the kernel does not write shows.
    """
    from factory.grasp.wrench import grasp_matrix

    B, m, _ = pos.shape
    G = wp.full((B, 6, 3 * m), np.nan, dtype=float, device=device)
    grasp_matrix(
        wp.array(pos, dtype=wp.vec3, device=device),
        wp.array(normal, dtype=wp.vec3, device=device),
        wp.zeros(B, dtype=wp.vec3, device=device),
        wp.ones(B, dtype=float, device=device),
        G,
    )
    return G


@pytest.fixture(scope="session")
def leap():
    from factory.hands import load_hand

    return load_hand("leap")
