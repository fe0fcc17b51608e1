import numpy as np
import pytest

from factory.teleop.operator import OperatorParams, Phase, minimum_jerk, operator_track

PRE = np.array([0.0, 0.0, 0.1, 1.0, 0.0, 0.0, 0.0, 0.1, 0.2])
GRASP = np.array([0.0, 0.0, 0.09, 1.0, 0.0, 0.0, 0.0, 0.8, 0.9])
SQUEEZE = np.array([0.0, 0.0, 0.09, 1.0, 0.0, 0.0, 0.0, 1.0, 1.1])
DOWN = np.array([0.0, 0.0, -1.0])


def test_minimum_jerk_profile():
    s = np.linspace(0, 1, 101)
    y = minimum_jerk(s)
    assert y[0] == 0 and y[-1] == 1 and np.all(np.diff(y) >= 0)
    np.testing.assert_allclose(np.gradient(y, s)[[0, -1]], 0.0, atol=0.02)


@pytest.mark.parametrize("seed", range(5))
def test_track_follows_the_protocol(seed):
    params = OperatorParams(tremor=0.0, overshoot_prob=0.5)
    track = operator_track(PRE, GRASP, SQUEEZE, DOWN, params, np.random.default_rng(seed))
    # The start lies on the cone behind the pre-grasp, at a drawn distance.
    back = track.wrist_pos[0] - PRE[:3]
    angle = np.degrees(np.arccos(back @ -DOWN / np.linalg.norm(back)))
    assert angle <= params.cone_deg + 1.0
    assert params.distance[0] * 0.8 < np.linalg.norm(back) <= params.distance[1]
    # Phases run in order; the approach ends at the pre-grasp.
    assert np.all(np.diff(track.phase) >= 0)
    assert set(np.unique(track.phase)) == set(Phase)
    last_approach = np.flatnonzero(track.phase == Phase.APPROACH)[-1]
    np.testing.assert_allclose(track.wrist_pos[last_approach], PRE[:3], atol=1e-9)
    np.testing.assert_allclose(track.finger_q[-1], SQUEEZE[7:])
    lift = (
        track.wrist_pos[-1, 2]
        - track.wrist_pos[np.flatnonzero(track.phase == Phase.LIFT)[0] - 1, 2]
    )
    assert lift == pytest.approx(params.lift_height)
    np.testing.assert_allclose(np.diff(track.t), 1.0 / params.control_hz)
    np.testing.assert_allclose(np.linalg.norm(track.wrist_quat, axis=1), 1.0)


def test_tremor_has_the_requested_size():
    params = OperatorParams(tremor=0.001, overshoot_prob=0.0, hold_s=10.0)
    calm = OperatorParams(tremor=0.0, overshoot_prob=0.0, hold_s=10.0)
    shaky = operator_track(PRE, GRASP, SQUEEZE, DOWN, params, np.random.default_rng(3))
    still = operator_track(PRE, GRASP, SQUEEZE, DOWN, calm, np.random.default_rng(3))
    hold = shaky.phase == Phase.HOLD
    assert abs((shaky.wrist_pos - still.wrist_pos)[hold].std() - 0.001) < 3e-4


def test_bad_ranges_are_rejected():
    with pytest.raises(ValueError) as err:
        OperatorParams(speed=(0.3, 0.1))
    assert str(err.value) == "speed: got [0.3, 0.1] (expected 0 <= min <= max)"


@pytest.mark.parametrize("seed", range(3))
def test_homing_arrives_straight_along_the_approach_axis(seed):
    """Pre-grasp fingers sit about 1 cm from the object: the last `homing_s` of the reach
    comes in along the approach axis, already oriented, with the hand opened wider."""
    params = OperatorParams(tremor=0.0, overshoot_prob=1.0)
    track = operator_track(PRE, GRASP, SQUEEZE, DOWN, params, np.random.default_rng(seed))
    approach = np.flatnonzero(track.phase == Phase.APPROACH)
    homing = approach[-int(np.ceil(params.homing_s * params.control_hz)) - 1 :]
    offset = track.wrist_pos[homing] - PRE[:3]
    along = offset @ -DOWN
    np.testing.assert_allclose(offset, along[:, None] * -DOWN, atol=1e-9)
    assert along[0] == pytest.approx(params.standoff) and np.all(np.diff(along) <= 1e-12)
    np.testing.assert_allclose(track.wrist_quat[homing], np.repeat(PRE[None, 3:7], len(homing), 0))
    assert np.all(track.finger_q[approach[0]] <= PRE[7:])  # GRASP flexes more than PRE
