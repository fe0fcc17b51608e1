"""DexPilot kinematic retargeting, solved batched in Warp for many sequences at once.

The cost (retargeting.md §3.2, Handa et al. 2020):

    C(q) = 1/2 sum_i s(d_i) ||(r_i(q) - f(d_i) r_hat_i) / u||^2 + gamma ||q||^2
           + delta ||q - q_prev||^2

over the task vectors of `hand.task_vectors` (palm -> tips, S1 primary -> thumb, S2
primary -> primary), with switching weights s and distancing function f (§3.4), pinch
projection with hysteresis (§3.6), the regulariser towards the open hand (§3.8), a warm
start from the previous unfiltered solution q_prev and a first-order low-pass filter
(§3.9). The delta term is dex-retargeting's temporal regulariser (§8.3): fingertip
targets leave a finger's joints redundant (three flexions for a fingertip in a plane),
and it keeps the solution on the branch the sequence started on instead of letting
gamma slide it towards the open hand.
Vectors are expressed in the operator frame (keypoints carry no fingertip orientation,
§3.10). The paper solves it with SLSQP; we solve the same bound-constrained nonlinear
least-squares problem with a projected Levenberg-Marquardt (Gauss-Newton) method, one
thread per sequence, forward kinematics and Jacobian fused into the thread, and the
whole sequence of frames inside one launch.
"""

from __future__ import annotations

import logging

import numpy as np
import warp as wp

from factory.teleop.types import DexPilotParams, RetargetHand, RetargetResult, VectorKind

logger = logging.getLogger(__name__)

wp.set_module_options({"enable_backward": False})

_S1 = wp.constant(int(VectorKind.S1))
_S2 = wp.constant(int(VectorKind.S2))


@wp.func
def _fk(
    worldid: int,
    # Model:
    body_parent: wp.array(dtype=int),
    body_pos: wp.array(dtype=wp.vec3),
    body_quat: wp.array(dtype=wp.quat),
    body_jnt: wp.array(dtype=int),
    jnt_axis: wp.array(dtype=wp.vec3),
    jnt_pos: wp.array(dtype=wp.vec3),
    point_body: wp.array(dtype=int),
    point_offset: wp.array(dtype=wp.vec3),
    # In:
    q_in: wp.array2d(dtype=float),
    # Out:
    xpos_out: wp.array2d(dtype=wp.vec3),
    xquat_out: wp.array2d(dtype=wp.quat),
    jaxis_out: wp.array2d(dtype=wp.vec3),
    janchor_out: wp.array2d(dtype=wp.vec3),
    point_out: wp.array2d(dtype=wp.vec3),
):
    """Forward kinematics of one hand in its root frame (MuJoCo's hinge convention)."""
    for b in range(body_parent.shape[0]):
        p = body_parent[b]
        pos = body_pos[b]
        rot = body_quat[b]
        if p >= 0:
            pos = xpos_out[worldid, p] + wp.quat_rotate(xquat_out[worldid, p], body_pos[b])
            rot = xquat_out[worldid, p] * body_quat[b]
        j = body_jnt[b]
        if j >= 0:
            anchor = pos + wp.quat_rotate(rot, jnt_pos[j])
            rot = rot * wp.quat_from_axis_angle(jnt_axis[j], q_in[worldid, j])
            pos = anchor - wp.quat_rotate(rot, jnt_pos[j])
            jaxis_out[worldid, j] = wp.quat_rotate(rot, jnt_axis[j])
            janchor_out[worldid, j] = anchor
        xpos_out[worldid, b] = pos
        xquat_out[worldid, b] = rot
    for i in range(point_body.shape[0]):
        b = point_body[i]
        point_out[worldid, i] = xpos_out[worldid, b] + wp.quat_rotate(
            xquat_out[worldid, b], point_offset[i]
        )


@wp.func
def _cost(
    worldid: int,
    # Model:
    vec_origin: wp.array(dtype=int),
    vec_task: wp.array(dtype=int),
    gamma: float,
    delta: float,
    inv_unit2: float,
    # In:
    q_in: wp.array2d(dtype=float),
    anchor_in: wp.array2d(dtype=float),
    point_in: wp.array2d(dtype=wp.vec3),
    weight_in: wp.array2d(dtype=float),
    target_in: wp.array2d(dtype=wp.vec3),
) -> float:
    """DexPilot cost at the forward kinematics in `point_in`."""
    c = float(0.0)  # noqa: UP018 (a dynamic Warp variable)
    for k in range(vec_origin.shape[0]):
        e = (
            point_in[worldid, vec_task[k]]
            - point_in[worldid, vec_origin[k]]
            - target_in[worldid, k]
        )
        c += 0.5 * weight_in[worldid, k] * wp.dot(e, e) * inv_unit2
    for j in range(q_in.shape[1]):
        dq = q_in[worldid, j] - anchor_in[worldid, j]
        c += gamma * q_in[worldid, j] * q_in[worldid, j] + delta * dq * dq
    return c


@wp.func
def _normal_equations(
    worldid: int,
    # Model:
    vec_origin: wp.array(dtype=int),
    vec_task: wp.array(dtype=int),
    point_jnt: wp.array2d(dtype=int),
    gamma: float,
    delta: float,
    inv_unit2: float,
    # In:
    q_in: wp.array2d(dtype=float),
    anchor_in: wp.array2d(dtype=float),
    point_in: wp.array2d(dtype=wp.vec3),
    jaxis_in: wp.array2d(dtype=wp.vec3),
    janchor_in: wp.array2d(dtype=wp.vec3),
    weight_in: wp.array2d(dtype=float),
    target_in: wp.array2d(dtype=wp.vec3),
    # Out:
    jac_out: wp.array2d(dtype=wp.vec3),
    hess_out: wp.array3d(dtype=wp.float64),
    grad_out: wp.array2d(dtype=wp.float64),
):
    """Gauss-Newton normal equations of the cost, regularisers included.

    Hessian J^T S J + 2 (gamma + delta) I, gradient J^T S e + 2 gamma q + 2 delta (q - anchor).
    Accumulated in float64: projected pinches weigh 400 against gamma, and the normal
    equations are too ill-conditioned for a float32 Cholesky factorisation.
    """
    nq = q_in.shape[1]
    gamma2 = wp.float64(2.0 * gamma)
    delta2 = wp.float64(2.0 * delta)
    for a in range(nq):
        qa = q_in[worldid, a]
        grad_out[worldid, a] = gamma2 * wp.float64(qa) + delta2 * wp.float64(
            qa - anchor_in[worldid, a]
        )
        for b in range(nq):
            hess_out[worldid, a, b] = wp.float64(0.0)
        hess_out[worldid, a, a] = gamma2 + delta2
    for k in range(vec_origin.shape[0]):
        o = vec_origin[k]
        t = vec_task[k]
        po = point_in[worldid, o]
        pt = point_in[worldid, t]
        e = pt - po - target_in[worldid, k]
        w = wp.float64(weight_in[worldid, k] * inv_unit2)
        for a in range(nq):
            axis = jaxis_in[worldid, a]
            anchor = janchor_in[worldid, a]
            col = wp.vec3(0.0)
            if point_jnt[t, a] != 0:
                col = col + wp.cross(axis, pt - anchor)
            if point_jnt[o, a] != 0:
                col = col - wp.cross(axis, po - anchor)
            jac_out[worldid, a] = col
            grad_out[worldid, a] += w * wp.float64(wp.dot(col, e))
        for a in range(nq):
            ja = jac_out[worldid, a]
            if wp.length_sq(ja) > 0.0:
                for b in range(a, nq):
                    v = w * wp.float64(wp.dot(ja, jac_out[worldid, b]))
                    hess_out[worldid, a, b] += v
                    if b != a:
                        hess_out[worldid, b, a] += v


@wp.func
def _held(q: float, g: wp.float64, lo: float, hi: float) -> bool:
    """Whether a joint sits on a bound its gradient pushes it past (an active bound)."""
    return (q <= lo and g > wp.float64(0.0)) or (q >= hi and g < wp.float64(0.0))


@wp.func
def _solve_free(
    worldid: int,
    lam: float,
    # In:
    hess_in: wp.array3d(dtype=wp.float64),
    grad_in: wp.array2d(dtype=wp.float64),
    held_in: wp.array2d(dtype=int),
    # Out:
    chol_out: wp.array3d(dtype=wp.float64),
    step_out: wp.array2d(dtype=wp.float64),
):
    """Solve (H + lam diag H) dq = -g for the free joints, dq = 0 for the held ones."""
    nq = grad_in.shape[1]
    damping = wp.float64(1.0 + lam)
    for a in range(nq):
        held_a = held_in[worldid, a] != 0
        step_out[worldid, a] = wp.where(held_a, wp.float64(0.0), -grad_in[worldid, a])
        for b in range(nq):
            v = hess_in[worldid, a, b]
            if a == b:
                v = wp.where(held_a, wp.float64(1.0), v * damping + wp.float64(1e-12))
            elif held_a or held_in[worldid, b] != 0:
                v = wp.float64(0.0)
            chol_out[worldid, a, b] = v
    # In-place Cholesky factorisation A = L L^T (lower triangle), then two triangular solves.
    for a in range(nq):
        s = chol_out[worldid, a, a]
        for k in range(a):
            s -= chol_out[worldid, a, k] * chol_out[worldid, a, k]
        d = wp.sqrt(wp.max(s, wp.float64(1e-30)))
        chol_out[worldid, a, a] = d
        for b in range(a + 1, nq):
            s2 = chol_out[worldid, b, a]
            for k in range(a):
                s2 -= chol_out[worldid, b, k] * chol_out[worldid, a, k]
            chol_out[worldid, b, a] = s2 / d
    for a in range(nq):
        s = step_out[worldid, a]
        for k in range(a):
            s -= chol_out[worldid, a, k] * step_out[worldid, k]
        step_out[worldid, a] = s / chol_out[worldid, a, a]
    for i in range(nq):
        a = nq - 1 - i
        s = step_out[worldid, a]
        for k in range(a + 1, nq):
            s -= chol_out[worldid, k, a] * step_out[worldid, k]
        step_out[worldid, a] = s / chol_out[worldid, a, a]


@wp.func
def _damped_step(
    worldid: int,
    # Model:
    jnt_lo: wp.array(dtype=float),
    jnt_hi: wp.array(dtype=float),
    lam: float,
    # In:
    q_in: wp.array2d(dtype=float),
    hess_in: wp.array3d(dtype=wp.float64),
    grad_in: wp.array2d(dtype=wp.float64),
    # Out:
    held_out: wp.array2d(dtype=int),
    chol_out: wp.array3d(dtype=wp.float64),
    step_out: wp.array2d(dtype=wp.float64),
    trial_out: wp.array2d(dtype=float),
) -> float:
    """Take a projected Newton step (Bertsekas 1982) with Levenberg-Marquardt damping.

    Joints on a bound that the gradient pushes past are held; so are joints on a bound
    that the free step would push past, and the step is solved again without them.
    Returns the largest joint change of the clamped trial point `trial_out`.
    """
    nq = q_in.shape[1]
    for a in range(nq):
        held_out[worldid, a] = int(
            _held(q_in[worldid, a], grad_in[worldid, a], jnt_lo[a], jnt_hi[a])
        )
    _solve_free(worldid, lam, hess_in, grad_in, held_out, chol_out, step_out)
    changed = int(0)  # noqa: UP018 (a dynamic Warp variable)
    for a in range(nq):
        qa = q_in[worldid, a]
        if _held(qa, -step_out[worldid, a], jnt_lo[a], jnt_hi[a]) and held_out[worldid, a] == 0:
            held_out[worldid, a] = 1
            changed = 1
    if changed != 0:
        _solve_free(worldid, lam, hess_in, grad_in, held_out, chol_out, step_out)
    largest = float(0.0)  # noqa: UP018 (a dynamic Warp variable)
    for a in range(nq):
        qa = q_in[worldid, a]
        qt = wp.clamp(qa + float(step_out[worldid, a]), jnt_lo[a], jnt_hi[a])
        trial_out[worldid, a] = qt
        largest = wp.max(largest, wp.abs(qt - qa))
    return largest


@wp.func
def _solve(
    worldid: int,
    # Model:
    body_parent: wp.array(dtype=int),
    body_pos: wp.array(dtype=wp.vec3),
    body_quat: wp.array(dtype=wp.quat),
    body_jnt: wp.array(dtype=int),
    jnt_axis: wp.array(dtype=wp.vec3),
    jnt_pos: wp.array(dtype=wp.vec3),
    jnt_lo: wp.array(dtype=float),
    jnt_hi: wp.array(dtype=float),
    point_body: wp.array(dtype=int),
    point_offset: wp.array(dtype=wp.vec3),
    point_jnt: wp.array2d(dtype=int),
    vec_origin: wp.array(dtype=int),
    vec_task: wp.array(dtype=int),
    gamma: float,
    delta: float,
    inv_unit2: float,
    n_iters: int,
    tol: float,
    # In:
    anchor_in: wp.array2d(dtype=float),
    weight_in: wp.array2d(dtype=float),
    target_in: wp.array2d(dtype=wp.vec3),
    # Out (solution_out is read as the start):
    solution_out: wp.array2d(dtype=float),
    trial_out: wp.array2d(dtype=float),
    xpos_out: wp.array2d(dtype=wp.vec3),
    xquat_out: wp.array2d(dtype=wp.quat),
    jaxis_out: wp.array2d(dtype=wp.vec3),
    janchor_out: wp.array2d(dtype=wp.vec3),
    point_out: wp.array2d(dtype=wp.vec3),
    jac_out: wp.array2d(dtype=wp.vec3),
    hess_out: wp.array3d(dtype=wp.float64),
    grad_out: wp.array2d(dtype=wp.float64),
    chol_out: wp.array3d(dtype=wp.float64),
    step_out: wp.array2d(dtype=wp.float64),
    held_out: wp.array2d(dtype=int),
) -> float:
    """Projected Levenberg-Marquardt from `solution_out`; returns the final cost."""
    nq = solution_out.shape[1]
    _fk(worldid, body_parent, body_pos, body_quat, body_jnt, jnt_axis, jnt_pos,
        point_body, point_offset, solution_out, xpos_out, xquat_out, jaxis_out,
        janchor_out, point_out)  # fmt: skip
    c = _cost(worldid, vec_origin, vec_task, gamma, delta, inv_unit2, solution_out, anchor_in,
              point_out, weight_in, target_in)  # fmt: skip
    _normal_equations(worldid, vec_origin, vec_task, point_jnt, gamma, delta, inv_unit2,
                      solution_out, anchor_in, point_out, jaxis_out, janchor_out, weight_in,
                      target_in, jac_out, hess_out, grad_out)  # fmt: skip
    lam = float(1e-3)  # noqa: UP018 (a dynamic Warp variable)
    for _it in range(n_iters):
        largest = _damped_step(worldid, jnt_lo, jnt_hi, lam, solution_out, hess_out,
                               grad_out, held_out, chol_out, step_out, trial_out)  # fmt: skip
        if largest < tol:
            break
        _fk(worldid, body_parent, body_pos, body_quat, body_jnt, jnt_axis, jnt_pos,
            point_body, point_offset, trial_out, xpos_out, xquat_out, jaxis_out,
            janchor_out, point_out)  # fmt: skip
        ct = _cost(worldid, vec_origin, vec_task, gamma, delta, inv_unit2, trial_out,
                   anchor_in, point_out, weight_in, target_in)  # fmt: skip
        if ct < c:
            c = ct
            lam = wp.max(lam * 0.2, 1e-7)
            for j in range(nq):
                solution_out[worldid, j] = trial_out[worldid, j]
            _normal_equations(worldid, vec_origin, vec_task, point_jnt, gamma, delta,
                              inv_unit2, solution_out, anchor_in, point_out, jaxis_out,
                              janchor_out, weight_in, target_in, jac_out, hess_out,
                              grad_out)  # fmt: skip
        else:
            lam = lam * 10.0
    return c


@wp.kernel
def _retarget(
    # Model:
    body_parent: wp.array(dtype=int),
    body_pos: wp.array(dtype=wp.vec3),
    body_quat: wp.array(dtype=wp.quat),
    body_jnt: wp.array(dtype=int),
    jnt_axis: wp.array(dtype=wp.vec3),
    jnt_pos: wp.array(dtype=wp.vec3),
    jnt_lo: wp.array(dtype=float),
    jnt_hi: wp.array(dtype=float),
    point_body: wp.array(dtype=int),
    point_offset: wp.array(dtype=wp.vec3),
    point_jnt: wp.array2d(dtype=int),
    vec_origin: wp.array(dtype=int),
    vec_task: wp.array(dtype=int),
    vec_kind: wp.array(dtype=int),
    operator_rot: wp.mat33,
    beta: float,
    eta1: float,
    eta2: float,
    gamma: float,
    delta: float,
    w_s1: float,
    w_s2: float,
    project_dist: float,
    escape_dist: float,
    lpf_alpha: float,
    inv_unit2: float,
    n_iters: int,
    n_iters_cold: int,
    tol: float,
    restart_ratio: float,
    # In:
    human_in: wp.array3d(dtype=wp.vec3),
    # Data in and out (streaming state, read then updated):
    projected_out: wp.array2d(dtype=int),
    solution_out: wp.array2d(dtype=float),
    filtered_out: wp.array2d(dtype=float),
    started_out: wp.array(dtype=int),
    prev_cost_out: wp.array(dtype=float),
    # Scratch:
    trial_out: wp.array2d(dtype=float),
    xpos_out: wp.array2d(dtype=wp.vec3),
    xquat_out: wp.array2d(dtype=wp.quat),
    jaxis_out: wp.array2d(dtype=wp.vec3),
    janchor_out: wp.array2d(dtype=wp.vec3),
    point_out: wp.array2d(dtype=wp.vec3),
    weight_out: wp.array2d(dtype=float),
    target_out: wp.array2d(dtype=wp.vec3),
    jac_out: wp.array2d(dtype=wp.vec3),
    hess_out: wp.array3d(dtype=wp.float64),
    grad_out: wp.array2d(dtype=wp.float64),
    chol_out: wp.array3d(dtype=wp.float64),
    step_out: wp.array2d(dtype=wp.float64),
    held_out: wp.array2d(dtype=int),
    best_out: wp.array2d(dtype=float),
    anchor_out: wp.array2d(dtype=float),
    # Out:
    qpos_out: wp.array3d(dtype=float),
    raw_out: wp.array3d(dtype=float),
    cost_out: wp.array2d(dtype=float),
    proj_out: wp.array3d(dtype=int),
):
    """Retarget one sequence (thread = sequence), every frame in order."""
    worldid = wp.tid()
    nq = solution_out.shape[1]
    for frame in range(human_in.shape[1]):
        # Switching weights and distancing function with hysteresis (§3.4, §3.6).
        for k in range(vec_origin.shape[0]):
            if vec_kind[k] == _S1:
                rh = human_in[worldid, frame, vec_task[k]] - human_in[worldid, frame, vec_origin[k]]
                d = wp.length(rh)
                if d <= project_dist:
                    projected_out[worldid, vec_origin[k]] = 1
                elif d > escape_dist:
                    projected_out[worldid, vec_origin[k]] = 0
        for k in range(vec_origin.shape[0]):
            o = vec_origin[k]
            t = vec_task[k]
            rh = human_in[worldid, frame, t] - human_in[worldid, frame, o]
            d = wp.length(rh)
            s = float(1.0)  # noqa: UP018 (a dynamic Warp variable)
            f = beta * d
            if vec_kind[k] == _S1 and projected_out[worldid, o] == 1:
                s = w_s1
                f = eta1
            if vec_kind[k] == _S2:
                both = projected_out[worldid, o] == 1 and projected_out[worldid, t] == 1
                if both and d <= project_dist:
                    s = w_s2
                    f = eta2
            weight_out[worldid, k] = s
            target_out[worldid, k] = operator_rot * (rh * (f / wp.max(d, 1e-9)))
        # Warm start: the first frame from the open hand (unless `DexPilot.reset` gave the
        # robot's joints), later ones from the last solution, which the temporal
        # regulariser anchors to.
        if started_out[worldid] == 0:
            for j in range(nq):
                solution_out[worldid, j] = wp.clamp(0.0, jnt_lo[j], jnt_hi[j])
        for j in range(nq):
            anchor_out[worldid, j] = solution_out[worldid, j]
        budget = wp.where(started_out[worldid] == 0, n_iters_cold, n_iters)
        c = _solve(worldid, body_parent, body_pos, body_quat, body_jnt, jnt_axis, jnt_pos,
                   jnt_lo, jnt_hi, point_body, point_offset, point_jnt, vec_origin, vec_task,
                   gamma, delta, inv_unit2, budget, tol, anchor_out, weight_out, target_out,
                   solution_out, trial_out, xpos_out, xquat_out, jaxis_out, janchor_out,
                   point_out, jac_out, hess_out, grad_out, chol_out, step_out, held_out)  # fmt: skip
        jump = c > restart_ratio * prev_cost_out[worldid]
        if restart_ratio > 0.0 and started_out[worldid] != 0 and jump:
            # The cost jumped: the warm start may have followed the tracked hand into
            # another basin. Solve again from the open hand and keep the lower cost.
            for j in range(nq):
                best_out[worldid, j] = solution_out[worldid, j]
                solution_out[worldid, j] = wp.clamp(0.0, jnt_lo[j], jnt_hi[j])
            c0 = _solve(worldid, body_parent, body_pos, body_quat, body_jnt, jnt_axis, jnt_pos,
                        jnt_lo, jnt_hi, point_body, point_offset, point_jnt, vec_origin,
                        vec_task, gamma, delta, inv_unit2, n_iters_cold, tol, anchor_out,
                        weight_out, target_out, solution_out, trial_out, xpos_out, xquat_out, jaxis_out,
                        janchor_out, point_out, jac_out, hess_out, grad_out, chol_out,
                        step_out, held_out)  # fmt: skip
            if c0 < c:
                c = c0
            else:
                for j in range(nq):
                    solution_out[worldid, j] = best_out[worldid, j]
        # First-order low-pass filter on the raw solution (§3.9).
        for j in range(nq):
            x = solution_out[worldid, j]
            y = x
            if started_out[worldid] != 0:
                y = filtered_out[worldid, j] + lpf_alpha * (x - filtered_out[worldid, j])
            filtered_out[worldid, j] = y
            qpos_out[worldid, frame, j] = y
            raw_out[worldid, frame, j] = x
        started_out[worldid] = 1
        prev_cost_out[worldid] = c
        cost_out[worldid, frame] = c
        for i in range(point_body.shape[0]):
            proj_out[worldid, frame, i] = projected_out[worldid, i]


class DexPilot:
    """Batched DexPilot retargeter for B sequences at once, on any Warp device.

    Each call to `retarget` continues the sequences from the state the last call left
    (projection flags, warm start, filter), so frames may be fed one at a time, as from a
    live tracker, or whole sequences at once.

    Args:
        hand: the hand to retarget to.
        batch: number of sequences B solved together.
        params: DexPilot constants.
        device: Warp device (`cpu`, `cuda:0`).

    """

    def __init__(
        self,
        hand: RetargetHand,
        batch: int,
        params: DexPilotParams | None = None,
        device: str = "cpu",
    ):
        self.hand = hand
        self.batch = batch
        self.params = params or DexPilotParams()
        self.device = device
        with wp.ScopedDevice(device):
            self._model = [
                wp.array(hand.body_parent, dtype=int),
                wp.array(hand.body_pos.astype(np.float32), dtype=wp.vec3),
                wp.array(hand.body_quat[:, [1, 2, 3, 0]].astype(np.float32), dtype=wp.quat),
                wp.array(hand.body_jnt, dtype=int),
                wp.array(hand.jnt_axis.astype(np.float32), dtype=wp.vec3),
                wp.array(hand.jnt_pos.astype(np.float32), dtype=wp.vec3),
                wp.array(hand.jnt_range[:, 0].astype(np.float32), dtype=float),
                wp.array(hand.jnt_range[:, 1].astype(np.float32), dtype=float),
                wp.array(hand.point_body, dtype=int),
                wp.array(hand.point_offset.astype(np.float32), dtype=wp.vec3),
                wp.array(hand.point_jnt, dtype=int),
                wp.array(hand.vec_origin, dtype=int),
                wp.array(hand.vec_task, dtype=int),
                wp.array(hand.vec_kind, dtype=int),
                wp.mat33(*hand.operator_rot.astype(np.float32).ravel()),
            ]
            nb, nq, npt, nv = len(hand.body_parent), hand.nq, hand.npoint, hand.nvec
            self._state = [
                wp.zeros((batch, npt), dtype=int),
                wp.zeros((batch, nq), dtype=float),
                wp.zeros((batch, nq), dtype=float),
                wp.zeros(batch, dtype=int),
                wp.zeros(batch, dtype=float),
            ]
            self._scratch = [
                wp.zeros((batch, nq), dtype=float),
                wp.zeros((batch, nb), dtype=wp.vec3),
                wp.zeros((batch, nb), dtype=wp.quat),
                wp.zeros((batch, nq), dtype=wp.vec3),
                wp.zeros((batch, nq), dtype=wp.vec3),
                wp.zeros((batch, npt), dtype=wp.vec3),
                wp.zeros((batch, nv), dtype=float),
                wp.zeros((batch, nv), dtype=wp.vec3),
                wp.zeros((batch, nq), dtype=wp.vec3),
                wp.zeros((batch, nq, nq), dtype=wp.float64),
                wp.zeros((batch, nq), dtype=wp.float64),
                wp.zeros((batch, nq, nq), dtype=wp.float64),
                wp.zeros((batch, nq), dtype=wp.float64),
                wp.zeros((batch, nq), dtype=int),
                wp.zeros((batch, nq), dtype=float),
                wp.zeros((batch, nq), dtype=float),
            ]

    def reset(self, qpos: np.ndarray | None = None) -> None:
        """Forget projection flags, warm start and filter state of every sequence.

        Args:
            qpos: (B, nq) the robot's joints when tracking starts, rad. Given, the first
                frame is warm-started from them and the filter starts there, as a rig
                starts from the hand's current pose (dex-retargeting's `set_qpos`);
                otherwise the first frame is solved from the open hand.

        Raises:
            ValueError: `qpos` does not have shape (B, nq).
        """
        for array in self._state:
            array.zero_()
        if qpos is None:
            return
        if qpos.shape != (self.batch, self.hand.nq):
            raise ValueError(
                f"qpos has shape {qpos.shape} (expected ({self.batch}, {self.hand.nq}))"
            )
        lo, hi = self.hand.jnt_range.T
        start = np.clip(qpos, lo, hi).astype(np.float32)
        _, solution, filtered, started, prev_cost = self._state
        solution.assign(start)
        filtered.assign(start)
        started.fill_(1)
        # No previous cost to compare with: the first frame never restarts.
        prev_cost.fill_(np.finfo(np.float32).max)

    def retarget(self, human: np.ndarray) -> RetargetResult:
        """Retarget the next T frames of every sequence.

        Args:
            human: (B, T, npoint, 3) human wrist and fingertip points in the human
                operator frame (`keypoints.human_points`), m.

        Returns:
            Joint targets, raw solutions, costs and projection flags per frame.

        Raises:
            ValueError: `human` does not have shape (B, T, npoint, 3).

        """
        expected = (self.batch, self.hand.npoint, 3)
        if human.ndim != 4 or (human.shape[0], *human.shape[2:]) != expected:
            raise ValueError(
                f"human points have shape {human.shape} (expected ({self.batch}, T, "
                f"{self.hand.npoint}, 3))"
            )
        p = self.params
        nframe = human.shape[1]
        with wp.ScopedDevice(self.device):
            human_wp = wp.array(np.ascontiguousarray(human, dtype=np.float32), dtype=wp.vec3)
            outputs = [
                wp.zeros((self.batch, nframe, self.hand.nq), dtype=float),
                wp.zeros((self.batch, nframe, self.hand.nq), dtype=float),
                wp.zeros((self.batch, nframe), dtype=float),
                wp.zeros((self.batch, nframe, self.hand.npoint), dtype=int),
            ]
            constants = [p.beta, p.eta1, p.eta2, p.gamma, p.delta, p.w_s1, p.w_s2,
                         p.project_dist, p.escape_dist, p.lpf_alpha, 1.0 / p.length_unit**2,
                         p.n_iters, p.n_iters_cold, p.tol, p.restart_ratio]  # fmt: skip
            wp.launch(
                _retarget,
                dim=self.batch,
                inputs=[*self._model, *constants, human_wp, *self._state, *self._scratch],
                outputs=outputs,
            )
            qpos, raw, cost, projected = (o.numpy() for o in outputs)
        return RetargetResult(qpos=qpos, raw=raw, cost=cost, projected=projected)
