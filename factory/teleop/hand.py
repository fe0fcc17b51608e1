"""The retargeting view of a hand: kinematic tree, fingertip points, operator frame.

Built from a hand pack's `HandModel` (tree arrays and the 21-point keypoint map). The
retargeting solver fuses forward kinematics and Jacobians into one thread per problem,
so it takes the tree as flat arrays rather than calling a separate kinematics launch.
"""

from __future__ import annotations

import logging

import numpy as np

from factory.hands.types import KEYPOINT_FINGERS, HandModel, JointType
from factory.teleop.tree import forward_tree, model_tree
from factory.teleop.types import RetargetHand, VectorKind, finger_keypoints

logger = logging.getLogger(__name__)

FRAME_KEYPOINTS = (0, 5, 9, 13)
"""Wrist and index, middle, ring bases: the keypoints the operator frame is built from."""


def operator_frame(keypoints: np.ndarray) -> np.ndarray:
    """Return the operator frame of hands given by 21-layout keypoints.

    The convention of dex-retargeting (retargeting.md §8.7): z from the wrist to the
    middle finger's base, y from the ring's base towards the index's base (towards the
    thumb on a right hand) made orthogonal to z, x = y x z (the palm normal).

    Args:
        keypoints: (..., 21, 3) keypoints; only 0, 5, 9 and 13 are read.

    Returns:
        (..., 3, 3) rotations whose columns are the x, y, z axes.

    """
    wrist, index, middle, ring = (keypoints[..., k, :] for k in FRAME_KEYPOINTS)
    z = middle - wrist
    z = z / np.linalg.norm(z, axis=-1, keepdims=True)
    x = np.cross(index - ring, z)
    x = x / np.linalg.norm(x, axis=-1, keepdims=True)
    y = np.cross(z, x)
    return np.stack([x, y, z], axis=-1)


def task_vectors(fingers: tuple[str, ...]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Return DexPilot's task vectors for fingertip points 1..n named by `fingers`.

    S1: each primary (non-thumb) finger -> thumb; S2: each pair of primary fingers;
    palm: the wrist (point 0) -> every fingertip; 10 vectors for four fingers, 15 for
    five (retargeting.md §3.3, §8.2).

    Returns:
        (origin, task, kind), each (nvec,) int32.

    """
    thumb = 1 + fingers.index("thumb")
    primary = [1 + i for i, f in enumerate(fingers) if f != "thumb"]
    rows = [(p, thumb, VectorKind.S1) for p in primary]
    rows += [(a, b, VectorKind.S2) for i, a in enumerate(primary) for b in primary[i + 1 :]]
    rows += [(0, 1 + i, VectorKind.PALM) for i in range(len(fingers))]
    origin, task, kind = (np.array(c, dtype=np.int32) for c in zip(*rows, strict=True))
    return origin, task, kind


def retarget_hand(model: HandModel, name: str = "hand") -> RetargetHand:
    """Build the retargeting view of a hand from its model.

    Args:
        model: the hand model; its keypoints must include the wrist (0), the thumb tip,
            one more fingertip and the index, middle and ring bases (5, 9, 13).
        name: hand name.

    Returns:
        The hand's `RetargetHand`.

    Raises:
        ValueError: a joint is not a hinge, a body has several joints, or a required
            keypoint is missing.

    """
    for j in range(model.njnt):
        if model.jnt_type[j] != JointType.HINGE:
            raise ValueError(f"joint {model.jnt_names[j]!r} is not a hinge (expected hinges only)")
    if np.any(model.body_jntnum > 1):
        raise ValueError("a body has several joints (expected one hinge per body)")
    valid = np.asarray(model.keypoint_valid, dtype=bool)
    tips = [(f, finger_keypoints(f)[3]) for f in KEYPOINT_FINGERS if valid[finger_keypoints(f)[3]]]
    required = [*FRAME_KEYPOINTS, finger_keypoints("thumb")[3]]
    missing = [k for k in required if not valid[k]]
    if missing or len(tips) < 2:
        raise ValueError(
            f"keypoints {missing} missing (expected the wrist, the thumb tip and bases 5, 9, 13)"
        )
    point_kp = [0] + [k for _, k in tips]
    tree = model_tree(model)
    body_jnt, parent = tree["body_jnt"], tree["body_parent"]
    point_body = np.asarray(model.keypoint_bodyid[point_kp], dtype=np.int32)
    point_jnt = np.zeros((len(point_kp), model.njnt), dtype=np.int32)
    for p, b in enumerate(point_body):
        while b >= 0:
            if body_jnt[b] >= 0:
                point_jnt[p, body_jnt[b]] = 1
            b = parent[b]
    fingers = tuple(f for f, _ in tips)
    origin, task, kind = task_vectors(fingers)
    keypoints = forward_tree(
        **tree,
        point_body=np.asarray(model.keypoint_bodyid, dtype=np.int32),
        point_offset=np.asarray(model.keypoint_pos, dtype=np.float64),
        q=np.zeros((1, model.njnt)),
    )[0]
    hand = RetargetHand(
        name=name,
        joint_names=tuple(model.jnt_names),
        **tree,
        jnt_range=np.asarray(model.jnt_range, dtype=np.float64),
        point_body=point_body,
        point_offset=np.asarray(model.keypoint_pos[point_kp], dtype=np.float64),
        point_jnt=point_jnt,
        fingers=fingers,
        operator_rot=operator_frame(keypoints),
        vec_origin=origin,
        vec_task=task,
        vec_kind=kind,
    )
    logger.debug("retarget hand %s: %d joints, fingers %s", name, hand.nq, fingers)
    return hand
