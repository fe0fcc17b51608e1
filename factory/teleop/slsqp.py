"""The paper's solver: per-frame SLSQP on the DexPilot cost, in NumPy and SciPy.

The reference our batched solver is measured against (`bench/retarget.py`, tests): the
same cost, targets, hysteresis, warm start and filter as `dexpilot.DexPilot`, one frame
at a time with analytic gradients (retargeting.md §3.9-3.10).
"""

from __future__ import annotations

import logging

import numpy as np
from scipy.optimize import minimize

from factory.geometry.rotations import quat_to_mat
from factory.teleop.types import DexPilotParams, RetargetHand, RetargetResult, VectorKind

logger = logging.getLogger(__name__)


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


def dexpilot_targets(
    hand: RetargetHand, params: DexPilotParams, human: np.ndarray, projected: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Return weights and root-frame targets for one frame, updating `projected` in place.

    Args:
        hand: the hand.
        params: DexPilot constants.
        human: (npoint, 3) human points in the operator frame, m.
        projected: (npoint,) int projection flag per point (S1 origin), updated.

    Returns:
        (nvec,) switching weights and (nvec, 3) targets in the robot's root frame.

    """
    r_h = human[hand.vec_task] - human[hand.vec_origin]
    d = np.linalg.norm(r_h, axis=1)
    for k in np.flatnonzero(hand.vec_kind == VectorKind.S1):
        if d[k] <= params.project_dist:
            projected[hand.vec_origin[k]] = 1
        elif d[k] > params.escape_dist:
            projected[hand.vec_origin[k]] = 0
    s, f = np.ones(hand.nvec), params.beta * d
    s1 = (hand.vec_kind == VectorKind.S1) & (projected[hand.vec_origin] == 1)
    s2 = (
        (hand.vec_kind == VectorKind.S2)
        & (projected[hand.vec_origin] == 1)
        & (projected[hand.vec_task] == 1)
        & (d <= params.project_dist)
    )
    s[s1], f[s1] = params.w_s1, params.eta1
    s[s2], f[s2] = params.w_s2, params.eta2
    target = (r_h / np.maximum(d, 1e-9)[:, None]) * f[:, None]
    return s, target @ hand.operator_rot.T


def dexpilot_cost(
    hand: RetargetHand,
    params: DexPilotParams,
    q: np.ndarray,
    s: np.ndarray,
    target: np.ndarray,
    anchor: np.ndarray,
) -> tuple[float, np.ndarray]:
    """Return the DexPilot cost and its analytic gradient at `q` (nq,).

    `anchor` (nq,) is the solve's start, which the temporal regulariser pulls towards.
    """
    points, jac = forward_points(hand, q[None], jacobian=True)
    r = points[0, hand.vec_task] - points[0, hand.vec_origin]
    e = (r - target) / params.length_unit
    j_vec = (jac[0, hand.vec_task] - jac[0, hand.vec_origin]) / params.length_unit
    dq = q - anchor
    cost = 0.5 * np.sum(s * np.sum(e * e, axis=1)) + params.gamma * q @ q + params.delta * dq @ dq
    grad = np.einsum("k,ki,kij->j", s, e, j_vec) + 2.0 * (params.gamma * q + params.delta * dq)
    return float(cost), grad


class SlsqpRetargeter:
    """Per-frame SLSQP DexPilot retargeting of one sequence (the paper's solver).

    Args:
        hand: the hand to retarget to.
        params: DexPilot constants (`n_iters` and `tol` are not used: SLSQP's own defaults
            with `ftol` 1e-9 stop it).

    """

    def __init__(self, hand: RetargetHand, params: DexPilotParams | None = None):
        self.hand = hand
        self.params = params or DexPilotParams()
        self.bounds = [tuple(r) for r in hand.jnt_range]

    def retarget(self, human: np.ndarray) -> RetargetResult:
        """Retarget one sequence from its first frame.

        Args:
            human: (T, npoint, 3) human points in the operator frame, m.

        Returns:
            The result with a batch dimension of 1.

        """
        hand, p = self.hand, self.params
        nframe = human.shape[0]
        qpos = np.zeros((nframe, hand.nq))
        raw = np.zeros((nframe, hand.nq))
        cost = np.zeros(nframe)
        proj_log = np.zeros((nframe, hand.npoint), dtype=np.int32)
        projected = np.zeros(hand.npoint, dtype=np.int32)
        x = np.clip(np.zeros(hand.nq), hand.jnt_range[:, 0], hand.jnt_range[:, 1])
        y = None
        for t in range(nframe):
            s, target = dexpilot_targets(hand, p, human[t], projected)
            res = minimize(
                lambda q, s=s, target=target, x=x: dexpilot_cost(hand, p, q, s, target, x),
                x,
                jac=True,
                method="SLSQP",
                bounds=self.bounds,
                options={"ftol": 1e-9, "maxiter": 200},
            )
            x = res.x
            y = x.copy() if y is None else y + p.lpf_alpha * (x - y)
            qpos[t], raw[t], cost[t], proj_log[t] = y, x, res.fun, projected
        return RetargetResult(
            qpos=qpos[None], raw=raw[None], cost=cost[None], projected=proj_log[None]
        )
