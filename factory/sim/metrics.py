"""Grasp-quality metrics: contact metrics at the grasp pose, gates, dataset statistics.

Contact metrics follow DexGraspBench `_eval_pene_and_contact`: the object geoms get
margin = gap = `contact_margin`, so contacts within that distance are reported with their
signed distance but exert no force, and one collision pass at the grasp pose gives
penetration (hand-object), self-penetration (hand-hand), the per-finger distance (capped
at the margin), and the number of hand bodies within `contact_threshold`. Dataset
statistics (SSR, FVR, energy AUC) are in `factory.sim.statistics`.
"""

from __future__ import annotations

import logging

import numpy as np

from factory.sim.scene import initial_qpos
from factory.sim.types import ContactMetrics, GraspSet, Protocol, Scene

logger = logging.getLogger(__name__)


def _contacts(scene: Scene, data, qpos: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Run collision at `qpos`; return (ncon, 2) geom ids and (ncon,) distances."""
    import mujoco

    data.qpos[:] = qpos
    mujoco.mj_kinematics(scene.model, data)
    mujoco.mj_collision(scene.model, data)
    n = data.ncon
    return np.array(data.contact.geom[:n]).reshape(n, 2), np.array(data.contact.dist[:n])


def contact_metrics(
    scene: Scene, grasps: GraspSet, protocol: Protocol, object_pose: np.ndarray
) -> ContactMetrics:
    """Compute the penetration and contact metrics of each grasp.

    Args:
        scene: a scene built with `margin=protocol.contact_margin` and hand-hand contacts on.
        grasps: the grasps.
        protocol: margin and thresholds.
        object_pose: (7,) object pose.

    Returns:
        The metrics, one row per grasp.

    """
    import mujoco

    data = mujoco.MjData(scene.model)
    nfinger = len(scene.finger_names)
    margin = protocol.contact_margin
    body = scene.model.geom_bodyid
    out = {
        "penetration": np.zeros(grasps.ngrasp),
        "self_penetration": np.zeros(grasps.ngrasp),
        "contact_dist": np.full((grasps.ngrasp, nfinger), margin),
        "tip_dist": np.full((grasps.ngrasp, nfinger), margin),
        "contact_count": np.zeros(grasps.ngrasp, dtype=np.int32),
        "pregrasp_penetration": np.zeros(grasps.ngrasp),
    }
    for stage, poses in (("grasp", grasps.grasp), ("pregrasp", grasps.pregrasp)):
        qpos = initial_qpos(scene, poses, object_pose)
        for i in range(grasps.ngrasp):
            geom, dist = _contacts(scene, data, qpos[i])
            hand = scene.geom_hand[geom]  # (ncon, 2)
            obj = scene.geom_object[geom]
            ho = (hand[:, 0] & obj[:, 1]) | (hand[:, 1] & obj[:, 0])
            hand_geom = np.where(hand[:, 0], geom[:, 0], geom[:, 1])[ho]
            ho_dist = dist[ho]
            pen = max(0.0, -float(ho_dist.min(initial=0.0)))
            if stage == "pregrasp":
                out["pregrasp_penetration"][i] = pen
                continue
            out["penetration"][i] = pen
            hh = hand[:, 0] & hand[:, 1]
            out["self_penetration"][i] = max(0.0, -float(dist[hh].min(initial=0.0)))
            finger = scene.geom_finger[hand_geom]
            tip = scene.geom_tip[hand_geom]
            for f in range(nfinger):
                on = finger == f
                out["contact_dist"][i, f] = min(margin, ho_dist[on].min(initial=margin))
                out["tip_dist"][i, f] = min(margin, ho_dist[on & tip].min(initial=margin))
            near = np.abs(ho_dist) < protocol.contact_threshold
            out["contact_count"][i] = len(set(body[hand_geom[near]].tolist()))
    return ContactMetrics(**out)


def contact_gate(metrics: ContactMetrics, scene: Scene, protocol: Protocol) -> np.ndarray:
    """Return (ngrasp,) True where the thumb tip and another fingertip touch the object.

    A fingertip touches when its distance at the grasp pose is below `gate_distance`.
    """
    near = metrics.tip_dist < protocol.gate_distance  # (ngrasp, nfinger)
    others = np.delete(near, scene.thumb, axis=1).any(axis=1)
    return near[:, scene.thumb] & others
