import numpy as np
import warp as wp

from factory.grasp.squeeze import squeeze_extrapolate


def test_extrapolate_keeps_the_grasp_root_and_doubles_the_joint_step():
    rng = np.random.default_rng(0)
    pre = rng.normal(size=(3, 9)).astype(np.float32)
    grasp = rng.normal(size=(3, 9)).astype(np.float32)
    s = squeeze_extrapolate(wp.array(pre, dtype=float), wp.array(grasp, dtype=float))
    np.testing.assert_array_equal(s[:, :7], grasp[:, :7])
    np.testing.assert_allclose(s[:, 7:], 2.0 * grasp[:, 7:] - pre[:, 7:], atol=1e-6)
