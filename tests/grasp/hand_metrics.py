"""Independent grasp metrics for the tests: analytic signed distances at FK'd hand points.

Fingertip links are measured at points of their collision geoms (the links the contacts
are on), every other link at its collision spheres shrunk onto its collision geoms.
"""

import numpy as np
import warp as wp

from factory.grasp.topology import link_surface_points, sphere_slack
from factory.hands import HandKinematics


def sdf(shape: tuple, x: np.ndarray) -> np.ndarray:
    """Signed distance (negative inside) to ("sphere", r) or ("box", extents), m."""
    if shape[0] == "sphere":
        return np.linalg.norm(x, axis=-1) - shape[1]
    q = np.abs(x) - 0.5 * np.asarray(shape[1])
    outside = np.linalg.norm(np.maximum(q, 0.0), axis=-1)
    return outside + np.minimum(q.max(axis=-1), 0.0)


def _world(pack, qpos, body, local):
    kin = HandKinematics(pack.model, "cpu")
    xpos, xquat = kin.forward(wp.array(np.asarray(qpos, np.float32), dtype=float))
    return kin.transform_points(xpos, xquat, np.asarray(body), np.asarray(local)).numpy()


def _tips(pack, shape, qpos):
    m = pack.model
    out = []
    for tip in m.fingertip_bodyid:
        pts = link_surface_points(m, int(tip))
        out.append(sdf(shape, _world(pack, qpos, np.full(len(pts), tip), pts)))  # (B, n)
    return out


def penetration(pack, shape, qpos) -> np.ndarray:
    """Return (B,) deepest penetration of the hand into the object, m (0 when none)."""
    m = pack.model
    keep = ~np.isin(m.sphere_bodyid, m.fingertip_bodyid)
    c = _world(pack, qpos, m.sphere_bodyid[keep], m.sphere_pos[keep])
    radius = (m.sphere_radius * (1.0 - sphere_slack(m)))[keep]  # fitted to the link geoms
    gaps = [sdf(shape, c) - radius[None], *_tips(pack, shape, qpos)]
    return np.maximum(-np.concatenate(gaps, axis=1).min(axis=1), 0.0)


def contact_distance(pack, shape, qpos) -> np.ndarray:
    """Return (B, nfinger) distance of each fingertip link's collision surface to the object, m."""
    return np.stack([np.maximum(d.min(axis=1), 0.0) for d in _tips(pack, shape, qpos)], axis=1)
