import numpy as np

from factory.teleop.keypoints import HumanHandParams, human_points, humanize, robot_keypoints
from factory.teleop.tree import forward_points

EXACT = HumanHandParams(size_std=0.0, bias_std=0.0, noise_std=0.0)


def test_human_points_are_the_robot_tips_shrunk_in_the_operator_frame(leap_pack, leap):
    rng = np.random.default_rng(0)
    lo, hi = leap.jnt_range.T
    q = rng.uniform(lo, hi, (3, 2, leap.nq)) * 0.5
    kp = robot_keypoints(leap_pack.model, q)  # (3, 2, 21, 3)
    assert np.isnan(kp[..., 17:, :]).all() and np.isfinite(kp[..., :17, :]).all()
    human, _ = humanize(kp, EXACT, rng)
    assert np.isfinite(human).all()  # the pinky is made up for a four-finger hand
    np.testing.assert_allclose(human[..., 0, :], kp[..., 0, :])
    pts = forward_points(leap, q.reshape(-1, leap.nq)).reshape(3, 2, leap.npoint, 3)
    expected = (pts - pts[..., :1, :]) @ leap.operator_rot * EXACT.scale
    np.testing.assert_allclose(human_points(human, leap), expected, atol=1e-9)


def test_noise_has_the_requested_size(leap_pack, leap):
    q = np.zeros((1, 400, leap.nq))
    kp = robot_keypoints(leap_pack.model, q)
    params = HumanHandParams(size_std=0.0, bias_std=0.0, noise_std=0.002)
    human, _ = humanize(kp, params, np.random.default_rng(1))
    clean, _ = humanize(kp, EXACT, np.random.default_rng(1))
    assert abs((human - clean)[..., :17, :].std() - 0.002) < 2e-4
