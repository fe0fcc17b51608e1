"""Squeeze poses: where the fingers are commanded past the grasp so they press the object.

- `extrapolate` (BODex, reference §7): root of the grasp, joints 2 q_grasp - q_pregrasp.
- `wrench` (Dexonomy's rule, §7): joints q_grasp + gain * J^T F with F_i the mean QP force
  of contact i over the six target wrenches (normal and friction parts, in the world
  frame), J the contact Jacobian, evaluated by a tape through FK; the root stays at the
  grasp.
"""

from __future__ import annotations

import logging

import numpy as np
import warp as wp

from factory.grasp.wrench import contact_frame
from factory.hands.kinematics import HandKinematics

wp.set_module_options({"enable_backward": False})

logger = logging.getLogger(__name__)


def squeeze_extrapolate(pregrasp: wp.array2d, grasp: wp.array2d) -> np.ndarray:
    """Return (B, nq) squeeze poses: grasp root, joints 2 q_grasp - q_pregrasp.

    Args:
        pregrasp: (B, nq) pre-grasp qpos.
        grasp: (B, nq) grasp qpos.

    """
    p = pregrasp.numpy().astype(np.float64)
    g = grasp.numpy().astype(np.float64)
    s = g.copy()
    s[:, 7:] = 2.0 * g[:, 7:] - p[:, 7:]
    return s


@wp.kernel
def _contact_force(
    # In:
    normal_in: wp.array2d(dtype=wp.vec3),
    force_in: wp.array2d(dtype=float),
    # Out:
    force_out: wp.array2d(dtype=wp.vec3),
):
    graspid, contactid = wp.tid()
    # the QP's contact frame: inward normal n (-outward) and its tangents d, e
    n = -normal_in[graspid, contactid]
    d, e = contact_frame(n)
    f = wp.vec3(0.0)
    for j in range(6):
        pid = graspid * 6 + j
        f += (
            force_in[3 * contactid, pid] * n
            + force_in[3 * contactid + 1, pid] * d
            + force_in[3 * contactid + 2, pid] * e
        )
    # the whole QP force, as Dexonomy's rule (with mu = 0.1 the friction parts are small)
    force_out[graspid, contactid] = f / 6.0


def squeeze_wrench(
    kin: HandKinematics,
    grasp: wp.array2d,
    contact_body: wp.array2d,
    contact_local: wp.array2d,
    normal: wp.array2d,
    force: wp.array2d,
    gain: float,
) -> np.ndarray:
    """Return (B, nq) squeeze poses: joints q_grasp + gain * J^T F, grasp root.

    Args:
        kin: the hand's kinematics.
        grasp: (B, nq) grasp qpos.
        contact_body: (B, m) link of each contact.
        contact_local: (B, m) vec3 contact points in their link frame, m.
        normal: (B, m) vec3 outward object normals at the contacts.
        force: (3m + 1, B*6) QP solutions at the grasp (`BatchedQP.x`).
        gain: joint displacement per unit of J^T F, rad per (N m).

    """
    d = grasp.device
    q = wp.clone(grasp)
    q.requires_grad = True
    F = wp.zeros(normal.shape, dtype=wp.vec3, device=d)
    wp.launch(_contact_force, dim=normal.shape, inputs=[normal, force], outputs=[F], device=d)
    tape = wp.Tape()
    with tape:
        xpos, xquat = kin.forward(q)
        pts = kin.transform_points(xpos, xquat, contact_body, contact_local)
    tape.backward(grads={pts: F})
    s = grasp.numpy().astype(np.float64)
    s[:, 7:] += gain * q.grad.numpy()[:, 7:]
    return s
