"""Wrench-space pieces of the BODex lower-level QP: friction pyramid, bounds, targets, G.

The lower-level problem of BODex (reference `bodex.md` §4.2, §8.3) for one grasp and one
unit target wrench t_j has the variables x = [f_1 .. f_m, k] (3m + 1): per contact a
force in its local frame (normal, tangent d, tangent e) and a free wrench scale k. Its
objective is ||G f - k t_j||^2 (plus a small normal-force regulariser used for the solve
only) and its constraints, all linear, are

- 8 pyramid facets per contact: cos(theta_e) f_2 + sin(theta_e) f_3 - mu f_1 <= 0;
- a normal-force bound per contact: f_min <= f_1 <= f_max;
- k >= k_lower;
- one row per pressure set S of the hand pack: sum_{i in S} f_{i,1} >= bound.

The constraint matrix does not depend on the pose, so it is built once on the host.
"""

from __future__ import annotations

import logging
from collections.abc import Sequence

import numpy as np
import warp as wp

from factory.grasp.types import QPLayout

wp.set_module_options({"enable_backward": False})

logger = logging.getLogger(__name__)

NPYRAMID = 8
NWRENCH = 6


def target_wrenches() -> np.ndarray:
    """Return the six unit target wrenches of BODex (`task_dict`, gamma 180).

    Returns:
        (6, 6) float32 rows [force xyz, torque xyz]: +-x, +-y, +-z pure forces.

    """
    t = np.zeros((NWRENCH, 6), np.float32)
    for axis in range(3):
        t[2 * axis, axis] = 1.0
        t[2 * axis + 1, axis] = -1.0
    return t


def build_layout(
    ncontact: int,
    mu: float,
    pressure: Sequence[tuple[Sequence[int], float]],
    *,
    f_min: float = 0.01,
    f_max: float = 1.0,
    k_lower: float = 0.2,
    reg: float = 0.01,
) -> QPLayout:
    """Build the pose-independent constraint rows of the lower-level QP.

    Args:
        ncontact: number of contacts m.
        mu: friction coefficient of the pyramid (BODex synthesis: 0.1); 0 makes it frictionless.
        pressure: (contact indices, lower bound on their summed normal force) per set.
        f_min: lower bound of each normal force.
        f_max: upper bound of each normal force.
        k_lower: lower bound of the wrench scale k.
        reg: weight of the normal-force regulariser sum f_{i,1}^2 (solve only).

    Returns:
        The layout with dense C (ncon, nvar), bounds l, u (ncon,) and the regulariser (nvar,).

    """
    nvar = 3 * ncontact + 1
    rows: list[np.ndarray] = []
    lower: list[float] = []
    upper: list[float] = []
    theta = 2.0 * np.pi * np.arange(NPYRAMID) / NPYRAMID
    for i in range(ncontact):
        for e in range(NPYRAMID):
            row = np.zeros(nvar)
            row[3 * i] = -mu
            row[3 * i + 1] = np.cos(theta[e])
            row[3 * i + 2] = np.sin(theta[e])
            rows.append(row)
            lower.append(-np.inf)
            upper.append(0.0)
    for i in range(ncontact):
        row = np.zeros(nvar)
        row[3 * i] = 1.0
        rows.append(row)
        lower.append(f_min)
        upper.append(f_max)
    row = np.zeros(nvar)
    row[-1] = 1.0
    rows.append(row)
    lower.append(k_lower)
    upper.append(np.inf)
    for ids, bound in pressure:
        row = np.zeros(nvar)
        for i in ids:
            row[3 * int(i)] = 1.0
        rows.append(row)
        lower.append(float(bound))
        upper.append(np.inf)
    regu = np.zeros(nvar)
    regu[0 : 3 * ncontact : 3] = reg
    return QPLayout(
        ncontact=ncontact,
        C=np.asarray(rows, np.float32),
        l=np.asarray(lower, np.float32),
        u=np.asarray(upper, np.float32),
        reg=regu.astype(np.float32),
    )


@wp.func
def contact_frame(n: wp.vec3):
    """Return the two tangents of a contact with unit normal n (BODex helper axis y, or z)."""
    helper = wp.vec3(0.0, 1.0, 0.0)
    if wp.abs(wp.dot(n, helper)) > 0.99:
        helper = wp.vec3(0.0, 0.0, 1.0)
    d = wp.normalize(wp.cross(n, helper))
    e = wp.cross(n, d)
    return d, e


@wp.kernel
def _grasp_matrix(
    # In:
    pos_in: wp.array2d(dtype=wp.vec3),
    normal_in: wp.array2d(dtype=wp.vec3),
    centre_in: wp.array(dtype=wp.vec3),
    length_in: wp.array(dtype=float),
    # Out:
    G_out: wp.array3d(dtype=float),
):
    graspid, contactid = wp.tid()
    n = normal_in[graspid, contactid]
    d, e = contact_frame(n)
    p = (pos_in[graspid, contactid] - centre_in[graspid]) / length_in[graspid]
    cols = wp.mat33(n[0], d[0], e[0], n[1], d[1], e[1], n[2], d[2], e[2])
    for c in range(3):
        axis = wp.vec3(cols[0, c], cols[1, c], cols[2, c])
        tau = wp.cross(p, axis)
        col = 3 * contactid + c
        for r in range(3):
            G_out[graspid, r, col] = axis[r]
            G_out[graspid, 3 + r, col] = tau[r]


def grasp_matrix(
    pos: wp.array2d,
    normal: wp.array2d,
    centre: wp.array,
    length: wp.array,
    G: wp.array3d,
) -> None:
    """Fill the grasp matrices G (B, 6, 3m) of B grasps (reference §4.3).

    Args:
        pos: (B, m) vec3 contact positions, m.
        normal: (B, m) vec3 unit inward normals (the direction a finger pushes).
        centre: (B,) vec3 object gravity centre, m.
        length: (B,) torque normalisation L (half the scaled OBB diagonal), m.
        G: (B, 6, 3m) output; column 3i + c is contact i's force axis c (n, d, e).

    """
    wp.launch(
        _grasp_matrix,
        dim=pos.shape,
        inputs=[pos, normal, centre, length],
        outputs=[G],
        device=pos.device,
    )
