import numpy as np
from scipy.spatial.transform import Rotation

from factory.grasp.seed import seed_poses
from factory.grasp.types import SynthesisOptions

from .meshes import sphere

R = 0.04


def _seeds(seed, n=32):
    init = np.zeros(9)
    init[3] = 1.0
    init[7:] = [0.3, -0.2]
    opts = SynthesisOptions(n_seeds=n)
    return seed_poses(sphere(R), np.eye(4), init, opts, np.random.default_rng(seed)), opts


def test_seeds_face_the_object_from_the_inflated_hull():
    qpos, opts = _seeds(0)
    r = np.linalg.norm(qpos[:, :3], axis=1)
    # palm on the hull inflated by 0.1 m, backed off by at most 0.03 m, shifted sideways +-0.03 m
    assert np.all(r >= R + opts.inflate - 2e-3)
    assert np.all(
        r <= np.sqrt((R + opts.inflate + opts.jitter_dist) ** 2 + 2 * opts.jitter_dist**2) + 1e-3
    )
    np.testing.assert_allclose(np.linalg.norm(qpos[:, 3:7], axis=1), 1.0, atol=1e-9)
    approach = Rotation.from_quat(qpos[:, [4, 5, 6, 3]]).as_matrix()[:, :, 0]
    cos = np.sum(approach * -qpos[:, :3] / r[:, None], axis=1)
    assert np.all(cos > np.cos(np.deg2rad(40)))
    np.testing.assert_array_equal(qpos[:, 7:], np.tile([0.3, -0.2], (32, 1)))


def test_seeds_are_deterministic_per_generator_and_jittered():
    a, _ = _seeds(5)
    b, _ = _seeds(5)
    c, _ = _seeds(6)
    np.testing.assert_array_equal(a, b)
    assert not np.allclose(a, c)
    assert len(np.unique(np.round(a[:, 3:7], 3), axis=0)) == len(a)  # rolls differ
