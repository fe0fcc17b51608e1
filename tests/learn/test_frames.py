"""The object's table frame: exact round trips, and a grasp moved on the table is the same input."""

from __future__ import annotations

import math

import numpy as np
import pytest
import torch

from factory.learn.policies import BCConfig, make_policy
from factory.learn.policies.frames import (
    heading,
    mat_from_6d,
    mat_to_6d,
    mat_to_quat,
    quat_to_mat,
    table_frame,
)
from factory.learn.policies.pretrained import FeatureSpec

NJOINT = 4


def _quats(n: int, generator: torch.Generator) -> torch.Tensor:
    return torch.nn.functional.normalize(
        torch.randn(n, 4, generator=generator, dtype=torch.float64), dim=-1
    )


def _yaw_quat(angle: float) -> torch.Tensor:
    return torch.tensor([math.cos(angle / 2), 0.0, 0.0, math.sin(angle / 2)], dtype=torch.float64)


def _quat_mul(a: torch.Tensor, b: torch.Tensor) -> torch.Tensor:
    aw, ax, ay, az = a.unbind(-1)
    bw, bx, by, bz = b.unbind(-1)
    return torch.stack([aw * bw - ax * bx - ay * by - az * bz, aw * bx + ax * bw + ay * bz - az * by,
                        aw * by - ax * bz + ay * bw + az * bx, aw * bz + ax * by - ay * bx + az * bw],
                       dim=-1)  # fmt: skip


def _move(pose: torch.Tensor, shift: torch.Tensor, angle: float) -> torch.Tensor:
    """Poses (..., 7) turned by `angle` about world z, then shifted by `shift` (2,) on the table."""
    rot = quat_to_mat(_yaw_quat(angle)).to(pose)
    pos = pose[..., :3] @ rot.T + torch.cat([shift, shift.new_zeros(1)])
    return torch.cat(
        [pos, _quat_mul(_yaw_quat(angle).to(pose).expand_as(pose[..., 3:7]), pose[..., 3:7])], -1
    )


def test_matrices_quaternions_and_6d_round_trip_exactly():
    g = torch.Generator().manual_seed(0)
    quat = torch.cat(
        [_quats(64, g), torch.tensor([[0.0, 1, 0, 0], [0, 0, 0.6, 0.8]], dtype=torch.float64)]
    )
    mat = quat_to_mat(quat)
    back = mat_to_quat(mat)
    sign = torch.sign((back * quat).sum(-1, keepdim=True))
    torch.testing.assert_close(back * sign, quat)  # the same rotation (q and -q), 180 deg ones too
    torch.testing.assert_close(mat_from_6d(mat_to_6d(mat)), mat)


def test_world_object_world_is_the_identity():
    g = torch.Generator().manual_seed(1)
    obj = torch.cat([torch.randn(8, 3, generator=g, dtype=torch.float64), _quats(8, g)], -1)
    frame = table_frame(obj)
    pose = torch.cat(
        [torch.randn(8, 5, 3, generator=g, dtype=torch.float64), _quats(40, g).view(8, 5, 4)], -1
    )
    back = frame.pose_out(frame.pose_in(pose))
    torch.testing.assert_close(back[..., :3], pose[..., :3])
    torch.testing.assert_close(quat_to_mat(back[..., 3:]), quat_to_mat(pose[..., 3:]))
    torch.testing.assert_close(
        frame.origin[:, 2], torch.zeros(8, dtype=torch.float64)
    )  # heights kept


def test_the_heading_turns_with_the_object_and_keeps_its_rest_pose_axis():
    flat = torch.tensor([[1.0, 0, 0, 0]], dtype=torch.float64)  # x and y both horizontal: x wins
    for angle in (0.3, 2.0, -2.9):
        yawed = _quat_mul(_yaw_quat(angle)[None], flat)
        assert float(heading(yawed)) == pytest.approx(angle)
    on_side = torch.tensor(
        [[math.cos(math.pi / 4), 0, math.sin(math.pi / 4), 0]], dtype=torch.float64
    )
    assert float(heading(on_side)) == pytest.approx(math.pi / 2)  # x points up: y gives it


def _policy_and_batch():
    n = 7 + NJOINT
    spec = FeatureSpec(
        shapes={"observation.state": (n,), "observation.environment_state": (7,),
                "observation.object_box": (6,), "action": (n,)},
        mean={k: np.full(s, 0.2, np.float32) for k, s in (("observation.state", (n,)), ("action", (n,)))},
        std={k: np.full(s, 0.5, np.float32) for k, s in (("observation.state", (n,)), ("action", (n,)))},
        fps=30.0,
    )  # fmt: skip
    config = BCConfig(history=3, horizon=4, n_action_steps=2, use_tactile=False, hidden_dims=(8,),
                      use_object_box=True)  # fmt: skip
    torch.manual_seed(0)
    policy = make_policy(config, spec).double()
    g = torch.Generator().manual_seed(2)
    b = 5
    tilt = _quats(b, g)
    obj = torch.cat([0.1 * torch.randn(b, 3, 3, generator=g, dtype=torch.float64),
                     tilt[:, None].expand(b, 3, 4)], -1)  # fmt: skip
    hand = torch.cat([0.1 * torch.randn(b, 3, 3, generator=g, dtype=torch.float64), _quats(3 * b, g).view(b, 3, 4),
                      torch.randn(b, 3, NJOINT, generator=g, dtype=torch.float64)], -1)  # fmt: skip
    act = torch.cat([0.1 * torch.randn(b, 4, 3, generator=g, dtype=torch.float64), _quats(4 * b, g).view(b, 4, 4),
                     torch.randn(b, 4, NJOINT, generator=g, dtype=torch.float64)], -1)  # fmt: skip
    box = torch.tensor([0.01, -0.02, 0.005, 0.03, 0.02, 0.04], dtype=torch.float64)
    batch = {"observation.state": hand, "observation.environment_state": obj, "action": act,
             "observation.object_box": box.expand(b, 3, 6),
             "action_is_pad": torch.zeros(b, 4, dtype=torch.bool)}  # fmt: skip
    return policy, batch


def _moved(batch, shift, angle):
    out = dict(batch)
    for key in ("observation.state", "observation.environment_state", "action"):
        if key not in batch:
            continue
        out[key] = torch.cat([_move(batch[key][..., :7], shift, angle), batch[key][..., 7:]], -1)
    return out


def test_a_grasp_moved_and_turned_on_the_table_is_the_same_input_and_output():
    policy, batch = _policy_and_batch()
    moved = _moved(batch, torch.tensor([0.07, -0.04], dtype=torch.float64), 2.4)
    inputs, _ = policy._inputs(batch)
    again, _ = policy._inputs(moved)
    for key in ("observation.state", "observation.environment_state", "observation.object_box",
                "action"):  # fmt: skip
        torch.testing.assert_close(again[key], inputs[key], msg=key)
    with torch.no_grad():
        assert float(policy(moved)[0]) == pytest.approx(float(policy(batch)[0]))
    # The executed (world) actions move with the object.
    chunk = policy.predict_action_chunk(batch)
    expected = _moved({"action": chunk}, torch.tensor([0.07, -0.04], dtype=torch.float64), 2.4)[
        "action"
    ]
    got = policy.predict_action_chunk(moved)
    torch.testing.assert_close(got[..., :3], expected[..., :3])
    torch.testing.assert_close(quat_to_mat(got[..., 3:7]), quat_to_mat(expected[..., 3:7]))
    torch.testing.assert_close(got[..., 7:], chunk[..., 7:])


def test_the_world_frame_is_not_invariant():
    import dataclasses

    policy, batch = _policy_and_batch()
    world = make_policy(dataclasses.replace(policy.config, frame="world"), policy.spec).double()
    moved = _moved(batch, torch.tensor([0.07, -0.04], dtype=torch.float64), 2.4)
    a, _ = world._inputs(batch)
    b, _ = world._inputs(moved)
    assert not torch.allclose(a["observation.state"], b["observation.state"])
