"""The paper's solver: per-frame SLSQP on the DexPilot cost, in NumPy and SciPy.

The reference our batched solver is measured against (`bench/retarget.py`, tests): the
same cost, targets, hysteresis, warm start and filter as `dexpilot.DexPilot`, one frame
at a time with analytic gradients (retargeting.md §3.9-3.10).
"""

from __future__ import annotations

import logging

import numpy as np
from scipy.optimize import minimize

from factory.teleop.tree import forward_points
from factory.teleop.types import DexPilotParams, RetargetHand, RetargetResult, VectorKind

logger = logging.getLogger(__name__)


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
