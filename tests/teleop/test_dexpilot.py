import numpy as np
import pytest

from factory.teleop.dexpilot import DexPilot
from factory.teleop.slsqp import SlsqpRetargeter
from factory.teleop.tree import forward_points
from factory.teleop.types import DexPilotParams

ROUND_TRIP_TOL = 0.005  # m, the bar
COST_TOL = 1e-4  # absolute slack on the DexPilot cost against SLSQP
NO_PINCH = DexPilotParams(project_dist=0.0, lpf_alpha=1.0)


def _sequences(hand, nseq, nframe, seed=0, reach=0.6):
    """Minimum-jerk joint paths from near the open hand to random poses and the human points
    they give (no noise): what a tracked hand closing on an object looks like."""
    rng = np.random.default_rng(seed)
    lo, hi = hand.jnt_range.T
    start = np.clip(0.1, lo, hi)
    goal = lo + (hi - lo) * rng.uniform(0.15, reach, (nseq, hand.nq))
    s = np.linspace(0.0, 1.0, nframe)
    s = (10 * s**3 - 15 * s**4 + 6 * s**5)[None, :, None]
    q = start * (1 - s) + goal[:, None] * s  # (B, T, nq)
    pts = forward_points(hand, q.reshape(-1, hand.nq)).reshape(nseq, nframe, hand.npoint, 3)
    human = (pts - pts[:, :, :1]) @ hand.operator_rot / 1.6
    return q, pts, human


def test_round_trip_reproduces_fingertips(leap):
    _, pts, human = _sequences(leap, nseq=8, nframe=20)
    result = DexPilot(leap, 8, NO_PINCH).retarget(human)
    got = forward_points(leap, result.raw.reshape(-1, leap.nq)).reshape(pts.shape)
    err = np.linalg.norm(got - pts, axis=-1)
    assert err.max() < ROUND_TRIP_TOL
    lo, hi = leap.jnt_range.T
    assert np.all(result.raw >= lo - 1e-6) and np.all(result.raw <= hi + 1e-6)


def test_matches_slsqp_on_the_same_cost(leap):
    _, _, human = _sequences(leap, nseq=2, nframe=4, seed=1)
    ours = DexPilot(leap, 2, NO_PINCH).retarget(human)
    for b in range(2):
        ref = SlsqpRetargeter(leap, NO_PINCH).retarget(human[b])
        assert np.all(ours.cost[b] <= ref.cost[0] + COST_TOL)


def test_pinch_projection_engages_and_releases_with_hysteresis(leap):
    _, _, human = _sequences(leap, nseq=1, nframe=1, reach=0.3)
    thumb = 1 + leap.fingers.index("thumb")
    index = 1 + leap.fingers.index("index")
    gaps = np.array([0.06, 0.04, 0.02, 0.01, 0.04, 0.045, 0.06, 0.04])
    frames = np.repeat(human[:, :1], len(gaps), axis=1)
    direction = np.array([0.0, 1.0, 0.0])
    frames[0, :, thumb] = frames[0, :, index] + gaps[:, None] * direction
    result = DexPilot(leap, 1, DexPilotParams(lpf_alpha=1.0)).retarget(frames)
    flags = result.projected[0, :, index]
    # Engages at <= 3 cm, holds through 4-4.5 cm, releases above 5 cm, stays off at 4 cm.
    np.testing.assert_array_equal(flags, [0, 0, 1, 1, 1, 1, 0, 0])
    tips = forward_points(leap, result.raw[0])
    pinch = np.linalg.norm(tips[:, thumb] - tips[:, index], axis=-1)
    # Projected, the pinch closes (target 0.1 mm) instead of copying 1.6 x the 1 cm gap.
    assert pinch[3] < 0.005 and pinch[0] > 0.05


def test_streaming_equals_whole_sequence_and_filter(leap):
    _, _, human = _sequences(leap, nseq=2, nframe=5, seed=2)
    params = DexPilotParams(lpf_alpha=0.3)
    whole = DexPilot(leap, 2, params).retarget(human)
    solver = DexPilot(leap, 2, params)
    steps = [solver.retarget(human[:, t : t + 1]) for t in range(5)]
    np.testing.assert_allclose(np.concatenate([s.qpos for s in steps], 1), whole.qpos, atol=1e-6)
    y, x = whole.qpos[:, :-1], whole.raw[:, 1:]
    np.testing.assert_allclose(whole.qpos[:, 1:], y + 0.3 * (x - y), atol=1e-5)
    solver.reset()
    np.testing.assert_allclose(solver.retarget(human).qpos, whole.qpos, atol=1e-6)


def test_wrong_shape_is_rejected(leap):
    with pytest.raises(ValueError) as err:
        DexPilot(leap, 2).retarget(np.zeros((3, 4, leap.npoint, 3)))
    assert str(err.value) == "human points have shape (3, 4, 5, 3) (expected (2, T, 5, 3))"


def test_params_reject_bad_hysteresis():
    with pytest.raises(ValueError) as err:
        DexPilotParams(project_dist=0.05, escape_dist=0.03)
    assert str(err.value) == "escape_dist (0.03) must be >= project_dist (0.05)"


def test_warm_start_from_the_robot_joints_keeps_their_branch(leap):
    """Fingertips leave each finger's joints redundant: solved from the open hand, a held
    pose is reached on another branch (up to 1.8 rad away); started from the robot's
    joints (`reset(qpos)`, as a rig starts), the solution and the filter stay on them."""
    q, _, human = _sequences(leap, nseq=8, nframe=20, reach=0.8)
    goal, frames = q[:, -1], np.repeat(human[:, -1:], 3, axis=1)
    params = DexPilotParams(project_dist=0.0, lpf_alpha=0.5, gamma=0.0, delta=2.0)
    cold = DexPilot(leap, 8, params).retarget(frames)
    assert np.abs(cold.raw[:, -1] - goal).max() > 0.5
    solver = DexPilot(leap, 8, params)
    solver.reset(goal)
    warm = solver.retarget(frames)
    np.testing.assert_allclose(warm.raw, np.repeat(goal[:, None], 3, axis=1), atol=1e-4)
    np.testing.assert_allclose(warm.qpos, warm.raw, atol=1e-4)
    with pytest.raises(ValueError) as err:
        solver.reset(goal[:3])
    assert str(err.value) == "qpos has shape (3, 16) (expected (8, 16))"
