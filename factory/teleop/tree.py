"""Forward kinematics of a hinge tree in NumPy (float64), with the point Jacobian.

The host-side reference kinematics of teleop: the SLSQP baseline needs analytic float64
Jacobians, and keypoint mapping needs plain points without a Warp launch. The batched,
differentiable FK of whole hand packs is `factory.hands.HandKinematics`.
"""

from __future__ import annotations

import numpy as np

from factory.geometry.rotations import quat_to_mat
from factory.hands.types import HandModel
from factory.teleop.types import RetargetHand


def _axis_angle_mat(axis: np.ndarray, angle: np.ndarray) -> np.ndarray:
    """Return (..., 3, 3) rotations about unit `axis` (3,) by `angle` (...)."""
    k = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    s, c = np.sin(angle)[..., None, None], np.cos(angle)[..., None, None]
    return np.eye(3) + s * k + (1 - c) * (k @ k)


def forward_tree(
    body_parent: np.ndarray,
    body_pos: np.ndarray,
    body_quat: np.ndarray,
    body_jnt: np.ndarray,
    jnt_axis: np.ndarray,
    jnt_pos: np.ndarray,
    point_body: np.ndarray,
    point_offset: np.ndarray,
    q: np.ndarray,
    point_jnt: np.ndarray | None = None,
):
    """Return body points of a hinge tree at joint angles `q`, in the root frame.

    Args:
        body_parent: (nbody,) parent index, -1 for the root; parents precede children.
        body_pos: (nbody, 3) position in the parent frame, m.
        body_quat: (nbody, 4) orientation in the parent frame, wxyz.
        body_jnt: (nbody,) hinge of each body, -1 for none.
        jnt_axis: (nq, 3) hinge axes in the body frame.
        jnt_pos: (nq, 3) hinge anchors in the body frame, m.
        point_body: (npoint,) body of each point.
        point_offset: (npoint, 3) points in their body frames, m.
        q: (B, nq) joint angles, rad.
        point_jnt: (npoint, nq) 1 where a joint moves a point; given, the Jacobian is
            returned too.

    Returns:
        (B, npoint, 3) points, m; with `point_jnt`, also (B, npoint, 3, nq) d point / d q.

    """
    nbatch = q.shape[0]
    body_rot = quat_to_mat(body_quat)
    nbody, nq = len(body_parent), q.shape[1]
    xpos = np.zeros((nbatch, nbody, 3))
    xmat = np.zeros((nbatch, nbody, 3, 3))
    axis_w = np.zeros((nbatch, nq, 3))
    anchor_w = np.zeros((nbatch, nq, 3))
    for b in range(nbody):
        p = body_parent[b]
        if p < 0:
            pos = np.broadcast_to(body_pos[b], (nbatch, 3)).copy()
            rot = np.broadcast_to(body_rot[b], (nbatch, 3, 3)).copy()
        else:
            pos = xpos[:, p] + xmat[:, p] @ body_pos[b]
            rot = xmat[:, p] @ body_rot[b]
        j = body_jnt[b]
        if j >= 0:
            anchor = pos + rot @ jnt_pos[j]
            rot = rot @ _axis_angle_mat(jnt_axis[j], q[:, j])
            pos = anchor - rot @ jnt_pos[j]
            axis_w[:, j] = rot @ jnt_axis[j]
            anchor_w[:, j] = anchor
        xpos[:, b], xmat[:, b] = pos, rot
    points = xpos[:, point_body] + np.einsum("bpij,pj->bpi", xmat[:, point_body], point_offset)
    if point_jnt is None:
        return points
    lever = points[:, :, None, :] - anchor_w[:, None, :, :]  # (B, npoint, nq, 3)
    jac = np.cross(axis_w[:, None], lever) * point_jnt[None, :, :, None]
    return points, np.moveaxis(jac, 2, 3)


def model_tree(model: HandModel, root_quat=(1.0, 0.0, 0.0, 0.0)) -> dict[str, np.ndarray]:
    """Return `forward_tree`'s body and joint arrays of a hand model (one hinge per body).

    The root body sits at the origin with orientation `root_quat` (wxyz).
    """
    body_quat = np.array(model.body_quat, dtype=np.float64)
    body_quat[0] = root_quat
    body_pos = np.array(model.body_pos, dtype=np.float64)
    body_pos[0] = 0.0
    return dict(
        body_parent=np.asarray(model.body_parentid, dtype=np.int32),
        body_pos=body_pos,
        body_quat=body_quat,
        body_jnt=np.where(model.body_jntnum > 0, model.body_jntadr, -1).astype(np.int32),
        jnt_axis=np.asarray(model.jnt_axis, dtype=np.float64),
        jnt_pos=np.asarray(model.jnt_pos, dtype=np.float64),
    )


def forward_points(hand: RetargetHand, q: np.ndarray, jacobian: bool = False):
    """Return the retargeting points of `hand` at joint angles `q` (B, nq), root frame.

    Returns:
        (B, npoint, 3) points, m; with `jacobian`, also (B, npoint, 3, nq).

    """
    return forward_tree(
        hand.body_parent, hand.body_pos, hand.body_quat, hand.body_jnt, hand.jnt_axis,
        hand.jnt_pos, hand.point_body, hand.point_offset, q,
        hand.point_jnt if jacobian else None,
    )  # fmt: skip
