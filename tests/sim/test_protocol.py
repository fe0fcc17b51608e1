import numpy as np
import pytest

from factory.geometry.rotations import slerp
from factory.sim import AngleCheck, get_preset, rotation_angle_deg
from factory.sim.protocol import block_verdict, check_steps, make_schedule
from factory.sim.types import FailReason


def _quat(axis, deg):
    axis = np.asarray(axis, float) / np.linalg.norm(axis)
    h = np.radians(deg) / 2
    return np.concatenate([[np.cos(h)], np.sin(h) * axis])


def test_angle_check_double_cover():
    """q and -q are one orientation: the peer's 2 acos(w) reads 360 deg, |w| reads 0."""
    q0 = _quat([0.3, -1.0, 0.5], 70.0)
    q = -_quat([0.3, -1.0, 0.5], 72.0)  # 2 deg further, stored with the other sign
    assert rotation_angle_deg(q0, q, AngleCheck.ABS) == pytest.approx(2.0, abs=1e-6)
    assert rotation_angle_deg(q0, q, AngleCheck.SIGNED) == pytest.approx(358.0, abs=1e-6)
    assert rotation_angle_deg(q0, -q0, AngleCheck.SIGNED) == pytest.approx(360.0)
    assert rotation_angle_deg(q0, -q0, AngleCheck.ABS) == pytest.approx(0.0, abs=1e-6)


def test_angle_agrees_when_signs_agree():
    q0 = _quat([1, 0, 0], 10.0)
    q = _quat([1, 0, 0], 22.0)
    for mode in AngleCheck:
        assert rotation_angle_deg(q0, q, mode) == pytest.approx(12.0, abs=1e-6)


def test_double_cover_fails_only_the_signed_check():
    protocol_peer = get_preset("dexgraspbench")
    protocol_ours = get_preset("factory")
    q0 = _quat([0, 0, 1], 30.0)
    angle_peer = rotation_angle_deg(q0, -q0, protocol_peer.angle_check)
    angle_ours = rotation_angle_deg(q0, -q0, protocol_ours.angle_check)
    held_peer, reason_peer, _ = block_verdict(
        np.zeros((1, 1)), np.array([[angle_peer]]), protocol_peer
    )
    held_ours, _, _ = block_verdict(np.zeros((1, 1)), np.array([[angle_ours]]), protocol_ours)
    assert not held_peer[0] and reason_peer[0] == FailReason.ROTATED
    assert held_ours[0]


def test_slerp_endpoints_and_shortest_arc():
    q0 = _quat([0, 0, 1], 0.0)[None]
    q1 = -_quat([0, 0, 1], 90.0)[None]  # other hemisphere: the short way is still 90 deg
    q = slerp(q0, q1, np.array([0.0, 0.5, 1.0]))[0]
    assert rotation_angle_deg(q0[0], q[1], AngleCheck.ABS) == pytest.approx(45.0)
    assert np.allclose(q[0], q0[0])
    assert q[2] @ q0[0] > 0  # stays in the start's hemisphere


def test_block_verdict_reasons():
    p = get_preset("factory")
    dpos = np.array([[0.0, 0.01, 0.06], [0.0, 0.0, 0.0], [0.0, np.nan, 0.0], [0.01, 0.02, 0.03]])
    dang = np.array([[0.0, 0.0, 0.0], [1.0, 16.0, 1.0], [0.0, 0.0, 0.0], [1.0, 2.0, 3.0]])
    held, reason, stop = block_verdict(dpos, dang, p)
    assert held.tolist() == [False, False, False, True]
    assert reason.tolist() == [FailReason.TRANSLATED, FailReason.ROTATED, FailReason.DIVERGED, 0]
    assert stop.tolist() == [2, 1, 1, 2]


def test_schedule_waypoints(leap, box, good_grasp):
    from factory.sim import build_scene

    p = get_preset("factory")
    scene = build_scene(leap, box, p)
    s = make_schedule(scene, good_grasp, p, np.array([0, 0, 0, 1.0, 0, 0, 0]))
    assert s.ctrl.shape == (1, 20, scene.model.nu)
    assert np.allclose(s.ctrl[0, 9], good_grasp.grasp[0, 7:])  # LEAP: one actuator per joint
    assert np.allclose(s.ctrl[0, 19], good_grasp.squeeze[0, 7:])
    assert np.allclose(
        s.mocap_pos[0, 0],
        good_grasp.pregrasp[0, :3] + 0.1 * (good_grasp.grasp[0, :3] - good_grasp.pregrasp[0, :3]),
    )
    assert check_steps(p).tolist() == [249 + 50 * k for k in range(10)]
