"""Grasp-quality metrics: contact metrics at the grasp pose, gates, dataset statistics.

Contact metrics follow DexGraspBench `_eval_pene_and_contact`: the object geoms get
margin = gap = `contact_margin`, so contacts within that distance are reported with their
signed distance but exert no force, and one collision pass at the grasp pose gives
penetration (hand-object), self-penetration (hand-hand), the per-finger distance (capped
at the margin), and the number of hand bodies within `contact_threshold`. The dataset
statistics are the peer's `task=stat` report: SSR, object success rate, FVR diversity
(PCA explained variance) and the ROC AUC of each energy term against success.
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


def ssr(success: np.ndarray) -> float:
    """Return the simulation success rate: successes / evaluated grasps (nan if none)."""
    return float(np.mean(success)) if len(success) else float("nan")


def object_success_rate(success_per_object: list[np.ndarray]) -> float:
    """Return the fraction of objects (object x scale) with at least one successful grasp."""
    if not success_per_object:
        return float("nan")
    return float(np.mean([bool(np.any(s)) for s in success_per_object]))


def _axis_angle(q: np.ndarray) -> np.ndarray:
    """(n, 4) wxyz -> (n, 3) axis-angle vectors (w made non-negative first)."""
    q = q / np.linalg.norm(q, axis=-1, keepdims=True)
    q = np.where(q[:, :1] < 0.0, -q, q)
    v = q[:, 1:]
    s = np.linalg.norm(v, axis=-1, keepdims=True)
    angle = 2.0 * np.arctan2(s, q[:, :1])
    return np.where(s > 1e-12, v / np.maximum(s, 1e-12) * angle, 2.0 * v)


def fvr(grasp_qpos: np.ndarray, ncomponent: int = 5) -> np.ndarray:
    """Return the cumulative explained-variance ratios of the first PCA components.

    The feature per grasp is [root translation (3), root axis-angle (3), joints (n)], the
    hand pose in the object frame (grasps are stored in it). FVR is the first entry:
    lower means more diverse.

    Args:
        grasp_qpos: (ngrasp, 7 + njoint) grasp poses in the object frame.
        ncomponent: how many components to report.

    Returns:
        (min(ncomponent, nfeature),) cumulative ratios (nan if fewer than 2 grasps).

    """
    feature = np.concatenate(
        [grasp_qpos[:, :3], _axis_angle(grasp_qpos[:, 3:7]), grasp_qpos[:, 7:]], axis=1
    )
    k = min(ncomponent, feature.shape[1])
    if feature.shape[0] < 2:
        return np.full(k, np.nan)
    centred = feature - feature.mean(axis=0)
    var = np.linalg.svd(centred, compute_uv=False) ** 2
    total = var.sum()
    if total <= 0.0:
        return np.full(k, np.nan)
    return np.cumsum(var / total)[:k]


def roc_auc(score: np.ndarray, label: np.ndarray) -> float:
    """Return the ROC AUC of `score` for the binary `label` (ties count half; nan if one class).

    Args:
        score: (n,) higher means more likely positive.
        label: (n,) bool.

    """
    label = np.asarray(label, dtype=bool)
    npos, nneg = int(label.sum()), int((~label).sum())
    if npos == 0 or nneg == 0:
        return float("nan")
    order = np.argsort(score, kind="mergesort")
    ranks = np.empty(len(score))
    sorted_score = np.asarray(score)[order]
    # Average ranks over ties (Mann-Whitney U).
    _, first, counts = np.unique(sorted_score, return_index=True, return_counts=True)
    for start, count in zip(first, counts, strict=True):
        ranks[order[start : start + count]] = start + (count + 1) / 2.0
    u = ranks[label].sum() - npos * (npos + 1) / 2.0
    return float(u / (npos * nneg))


def energy_auc(energies: dict[str, np.ndarray], success: np.ndarray) -> dict[str, float]:
    """Return, per energy term, the ROC AUC of low energy predicting simulated success.

    Args:
        energies: term -> (ngrasp,) energy (lower is better).
        success: (ngrasp,) bool.

    Returns:
        term -> AUC in [0, 1]; 0.5 is chance, 1 means energy ranks grasps perfectly.

    """
    return {
        term: roc_auc(-np.asarray(e, dtype=np.float64), success)
        for term, e in sorted(energies.items())
    }
