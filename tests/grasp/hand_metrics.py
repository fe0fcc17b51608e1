"""Independent grasp metrics for the tests: analytic signed distances at FK'd spheres."""

import numpy as np
import warp as wp

from factory.hands import HandKinematics


def sdf(shape: tuple, x: np.ndarray) -> np.ndarray:
    """Signed distance (negative inside) to ("sphere", r) or ("box", extents), m."""
    if shape[0] == "sphere":
        return np.linalg.norm(x, axis=-1) - shape[1]
    q = np.abs(x) - 0.5 * np.asarray(shape[1])
    outside = np.linalg.norm(np.maximum(q, 0.0), axis=-1)
    return outside + np.minimum(q.max(axis=-1), 0.0)


def sphere_gaps(pack, shape, qpos: np.ndarray) -> np.ndarray:
    """Return (B, ns) signed gaps (distance - radius) of the hand's spheres to the object, m."""
    m = pack.model
    kin = HandKinematics(m, "cpu")
    xpos, xquat = kin.forward(wp.array(np.asarray(qpos, np.float32), dtype=float))
    centres = kin.transform_points(xpos, xquat, m.sphere_bodyid, m.sphere_pos).numpy()
    return sdf(shape, centres) - m.sphere_radius[None]


def penetration(pack, shape, qpos) -> np.ndarray:
    """Return (B,) deepest sphere penetration, m (0 when none)."""
    return np.maximum(-sphere_gaps(pack, shape, qpos).min(axis=1), 0.0)


def contact_distance(pack, shape, qpos) -> np.ndarray:
    """Return (B, nfinger) distance of each fingertip link's spheres to the object, m."""
    m = pack.model
    gaps = sphere_gaps(pack, shape, qpos)
    out = np.zeros((len(qpos), m.nfinger))
    for f, tip in enumerate(m.fingertip_bodyid):
        out[:, f] = np.maximum(gaps[:, m.sphere_bodyid == tip].min(axis=1), 0.0)
    return out
