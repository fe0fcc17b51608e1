"""Warp FK against MuJoCo's own `mj_kinematics`, and its Tape gradient against finite differences."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest
import warp as wp

from factory.hands import HandKinematics, hand_spec, load_hand, wxyz_to_xyzw, xyzw_to_wxyz
from factory.hands.check import random_qpos

POS_TOL = 1e-5  # m, the bar
QUAT_TOL = 1e-5
NSAMPLE = 8


def mujoco_poses(pack, qpos: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    m = hand_spec(pack).compile()
    d = mujoco.MjData(m)
    xpos, xquat = [], []
    for q in qpos:
        d.qpos[:] = q
        mujoco.mj_kinematics(m, d)
        xpos.append(d.xpos[1:].copy())
        xquat.append(d.xquat[1:].copy())
    return np.array(xpos), np.array(xquat)


@pytest.mark.parametrize("name", ["leap", "shadow", "allegro"])
def test_forward_matches_mujoco(name, request):
    pack = request.getfixturevalue(name)
    qpos = random_qpos(pack, np.random.default_rng(1), NSAMPLE)
    kin = HandKinematics(pack.model, device="cpu")
    q = wp.array(qpos.astype(np.float32), dtype=float)
    xpos_out = wp.full((NSAMPLE, pack.model.nbody), wp.vec3(np.inf, np.inf, np.inf), dtype=wp.vec3)
    xquat_out = wp.full((NSAMPLE, pack.model.nbody), wp.quat(np.inf, 0.0, 0.0, 0.0), dtype=wp.quat)
    kin.forward(q, xpos_out, xquat_out)
    ref_pos, ref_quat = mujoco_poses(pack, qpos)
    got_quat = xyzw_to_wxyz(xquat_out.numpy())
    sign = np.sign(np.sum(got_quat * ref_quat, axis=-1, keepdims=True))
    np.testing.assert_allclose(xpos_out.numpy(), ref_pos, atol=POS_TOL, rtol=0)
    np.testing.assert_allclose(sign * got_quat, ref_quat, atol=QUAT_TOL, rtol=0)


def test_forward_ignores_root_file_pose(leap):
    # LEAP's palm sits at 0 0 0.1, rotated 180 deg about x, in the file: the root pose is qpos's.
    kin = HandKinematics(leap.model)
    xpos, xquat = kin.forward_numpy(leap.model.init_qpos)
    np.testing.assert_allclose(xpos[0], 0.0, atol=1e-7)
    np.testing.assert_allclose(xquat[0], [1, 0, 0, 0], atol=1e-7)


def test_pinch_hand_with_slide_and_two_joints_per_body(pinch_dir):
    pack = load_hand(pinch_dir / "pinch.yaml")
    assert pack.joint_names == ("left_j1", "left_j2", "left_slide", "right_j1", "right_j2")
    qpos = random_qpos(pack, np.random.default_rng(2), 4)
    xpos, xquat = HandKinematics(pack.model).forward_numpy(qpos)
    ref_pos, ref_quat = mujoco_poses(pack, qpos)
    np.testing.assert_allclose(xpos, ref_pos, atol=POS_TOL, rtol=0)
    np.testing.assert_allclose(np.abs(np.sum(xquat * ref_quat, -1)), 1.0, atol=1e-6)


def test_transform_points_shared_and_batched(leap):
    model = leap.model
    qpos = random_qpos(leap, np.random.default_rng(3), 3)
    kin = HandKinematics(model)
    xpos, xquat = kin.forward(wp.array(qpos.astype(np.float32), dtype=float))
    shared = kin.transform_points(xpos, xquat, model.contact_bodyid, model.contact_pos).numpy()
    body = np.tile(model.contact_bodyid, (3, 1))
    local = np.tile(model.contact_pos, (3, 1, 1))
    batched = kin.transform_points(
        xpos, xquat, wp.array(body, dtype=int), wp.array(local.astype(np.float32), dtype=wp.vec3)
    ).numpy()
    pos, quat = xpos.numpy(), xyzw_to_wxyz(xquat.numpy())
    expected = np.zeros_like(shared)
    for w in range(3):
        for i, (b, p) in enumerate(zip(model.contact_bodyid, model.contact_pos, strict=True)):
            out = np.zeros(3)
            mujoco.mju_rotVecQuat(out, p, quat[w, b].astype(np.float64))
            expected[w, i] = pos[w, b] + out
    np.testing.assert_allclose(shared, expected, atol=1e-6)
    np.testing.assert_allclose(batched, expected, atol=1e-6)


def test_tape_gradient_matches_finite_differences(leap):
    """d(sum w . world contact points)/d qpos from wp.Tape vs central differences on MuJoCo."""
    model = leap.model
    rng = np.random.default_rng(4)
    qpos = random_qpos(leap, rng, 2)
    weights = rng.normal(size=(2, model.ncontact, 3))
    kin = HandKinematics(model)
    q = wp.array(qpos.astype(np.float32), dtype=float, requires_grad=True)
    w = wp.array(weights.astype(np.float32), dtype=wp.vec3)
    loss = wp.zeros(1, dtype=float, requires_grad=True)

    @wp.kernel
    def dot_sum(
        a: wp.array2d(dtype=wp.vec3), b: wp.array2d(dtype=wp.vec3), out: wp.array(dtype=float)
    ):
        i, j = wp.tid()
        wp.atomic_add(out, 0, wp.dot(a[i, j], b[i, j]))

    tape = wp.Tape()
    with tape:
        xpos, xquat = kin.forward(q)
        pts = kin.transform_points(xpos, xquat, model.contact_bodyid, model.contact_pos)
        wp.launch(dot_sum, dim=pts.shape, inputs=[pts, w, loss])
    assert xpos.requires_grad and pts.requires_grad
    tape.backward(loss)
    grad = q.grad.numpy()

    m = hand_spec(leap).compile()
    d = mujoco.MjData(m)

    def value(qq: np.ndarray, world: int) -> float:
        d.qpos[:] = qq
        mujoco.mj_kinematics(m, d)
        total = 0.0
        for i, (b, p) in enumerate(zip(model.contact_bodyid, model.contact_pos, strict=True)):
            world_pt = d.xpos[b + 1] + d.xmat[b + 1].reshape(3, 3) @ p
            total += weights[world, i] @ world_pt
        return total

    eps = 1e-6
    fd = np.zeros_like(qpos)
    for world in range(2):
        for k in range(model.nq):
            plus, minus = qpos[world].copy(), qpos[world].copy()
            plus[k] += eps
            minus[k] -= eps
            fd[world, k] = (value(plus, world) - value(minus, world)) / (2 * eps)
    np.testing.assert_allclose(grad, fd, atol=2e-4, rtol=2e-3)


def test_quaternion_order_helpers_round_trip():
    wxyz = np.array([[0.5, 0.1, 0.2, 0.3]])
    assert wxyz_to_xyzw(wxyz).tolist() == [[0.1, 0.2, 0.3, 0.5]]
    np.testing.assert_array_equal(xyzw_to_wxyz(wxyz_to_xyzw(wxyz)), wxyz)


def test_forward_rejects_wrong_qpos_shape(leap):
    kin = HandKinematics(leap.model)
    with pytest.raises(ValueError, match=r"qpos has shape \(2, 22\) \(expected \(B, 23\)\)"):
        kin.forward(wp.zeros((2, 22), dtype=float))


def test_forward_rejects_float64_qpos(leap):
    kin = HandKinematics(leap.model)
    with pytest.raises(ValueError, match=r"^qpos has dtype float64 \(expected float32\)$"):
        kin.forward(wp.zeros((2, 23), dtype=wp.float64))
