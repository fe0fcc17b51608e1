"""Dataset statistics of validated grasps: DexGraspBench's `task=stat` report.

SSR, object success rate, FVR diversity (PCA explained variance of the grasp poses) and
the ROC AUC of each energy term against success. Pure NumPy; `nan` where a statistic is
undefined (no grasps, one class only), which the report renders as null.
"""

from __future__ import annotations

import numpy as np


def ssr(success: np.ndarray) -> float:
    """Return the simulation success rate: successes / evaluated grasps (nan if none)."""
    return float(np.mean(success)) if len(success) else float("nan")


def object_success_rate(success_per_object: list[np.ndarray]) -> float:
    """Return the fraction of objects (object x scale) with at least one successful grasp."""
    if not success_per_object:
        return float("nan")
    return float(np.mean([bool(np.any(s)) for s in success_per_object]))


def grasp_features(qpos: np.ndarray) -> np.ndarray:
    """Return DexGraspBench's diversity features: [root xyz, root axis-angle, joints].

    Args:
        qpos: (G, 7 + n) grasp poses, root quaternion wxyz, in the object frame.

    Returns:
        (G, 6 + n) features.
    """
    quat = qpos[:, 3:7] / np.linalg.norm(qpos[:, 3:7], axis=1, keepdims=True)
    quat = np.where(quat[:, :1] < 0, -quat, quat)  # w >= 0: angle in [0, pi]
    sin = np.linalg.norm(quat[:, 1:], axis=1)
    angle = 2 * np.arctan2(sin, quat[:, 0])
    axis = np.divide(
        quat[:, 1:], sin[:, None], out=np.zeros_like(quat[:, 1:]), where=sin[:, None] > 0
    )
    return np.concatenate([qpos[:, :3], axis * angle[:, None], qpos[:, 7:]], axis=1)


def fvr(grasp_qpos: np.ndarray, ncomponent: int = 5) -> np.ndarray:
    """Return the cumulative explained-variance ratios of the first PCA components.

    The first entry is DexGraspBench's FVR: lower means more diverse grasps.

    Args:
        grasp_qpos: (G, 7 + n) grasp poses in the object frame.
        ncomponent: how many components to report.

    Returns:
        (min(ncomponent, nfeature),) cumulative ratios (nan if fewer than 2 grasps).
    """
    feature = grasp_features(grasp_qpos)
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

    It equals the Mann-Whitney U statistic over (#positive x #negative).

    Args:
        score: (n,) higher means more likely positive.
        label: (n,) bool.
    """
    from scipy.stats import rankdata

    label = np.asarray(label, dtype=bool)
    npos, nneg = int(label.sum()), int((~label).sum())
    if npos == 0 or nneg == 0:
        return float("nan")
    ranks = rankdata(score)
    return float((ranks[label].sum() - npos * (npos + 1) / 2) / (npos * nneg))


def roc_curve(score: np.ndarray, label: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Return (false positive rate, true positive rate) over every threshold, from (0, 0)."""
    order = np.argsort(-score, kind="stable")
    hits = np.asarray(label, dtype=bool)[order]
    tpr = np.concatenate([[0.0], np.cumsum(hits) / max(hits.sum(), 1)])
    fpr = np.concatenate([[0.0], np.cumsum(~hits) / max((~hits).sum(), 1)])
    return fpr, tpr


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
