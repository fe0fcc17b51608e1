"""Hand keypoints in the 21-point MediaPipe/MANO layout: robot -> human scale, human -> targets.

No human recordings ship with the factory, so the operator's tracked hand is synthesised:
the robot's own keypoints along a grasp, shrunk about the wrist to human size, given a
pinky where the robot has none, and perturbed like a hand tracker's output (a per-sequence
hand-size and per-keypoint bias plus per-frame noise). The same `human_points` turns real
or synthetic keypoints into the retargeting points DexPilot consumes.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass

import numpy as np

from factory.hands.types import NKEYPOINT
from factory.teleop.hand import operator_frame
from factory.teleop.tree import forward_tree, model_tree
from factory.teleop.types import RetargetHand, finger_keypoints

logger = logging.getLogger(__name__)


@dataclass(frozen=True, kw_only=True)
class HumanHandParams:
    """How robot keypoints become a tracked human hand.

    Attributes:
        scale: human length / robot length about the wrist (1 / DexPilot's beta).
        size_std: relative std of the per-sequence hand size.
        bias_std: std of a per-sequence offset of each keypoint, m (hand shape).
        noise_std: std of per-frame tracking noise on each keypoint, m.

    """

    scale: float = 1.0 / 1.6
    size_std: float = 0.03
    bias_std: float = 0.001
    noise_std: float = 0.002


def robot_keypoints(model, q: np.ndarray) -> np.ndarray:
    """Return a hand's 21 keypoints in its root frame at finger joint angles `q`.

    Args:
        model: the hand's `HandModel` (tree arrays and keypoint map).
        q: (..., njnt) finger joint angles, rad.

    Returns:
        (..., 21, 3) keypoints, m; NaN where the hand has no such keypoint.

    """
    lead = q.shape[:-1]
    points = forward_tree(
        **model_tree(model),
        point_body=np.asarray(model.keypoint_bodyid),
        point_offset=np.asarray(model.keypoint_pos, dtype=np.float64),
        q=q.reshape(-1, q.shape[-1]),
    )
    points[:, ~np.asarray(model.keypoint_valid, dtype=bool)] = np.nan
    return points.reshape(*lead, NKEYPOINT, 3)


def humanize(
    keypoints: np.ndarray, params: HumanHandParams, rng: np.random.Generator
) -> np.ndarray:
    """Turn robot keypoint sequences into tracked-human-hand keypoint sequences.

    Args:
        keypoints: (B, T, 21, 3) robot keypoints (NaN for missing ones), any frame, m.
        params: the human hand model.
        rng: random generator.

    Returns:
        (B, T, 21, 3) human keypoints in the same frame, wrist kept in place, m.

    """
    kp = keypoints.copy()
    wrist = kp[:, :, :1]
    nseq = kp.shape[0]
    relative = 1.0 + params.size_std * rng.standard_normal(nseq)
    kp = wrist + (kp - wrist) * (params.scale * relative)[:, None, None, None]
    pinky = list(finger_keypoints("pinky"))
    if np.isnan(kp[:, :, pinky]).any():
        # A four-finger hand: the pinky mirrors the middle about the ring, 15 % shorter.
        ring, middle = list(finger_keypoints("ring")), list(finger_keypoints("middle"))
        mirrored = 2.0 * kp[:, :, ring] - kp[:, :, middle]
        kp[:, :, pinky] = wrist + 0.85 * (mirrored - wrist)
    kp = kp + params.bias_std * rng.standard_normal((nseq, 1, NKEYPOINT, 3))
    kp = kp + params.noise_std * rng.standard_normal(kp.shape)
    return kp, relative


def calibrate(points: np.ndarray, relative: np.ndarray) -> np.ndarray:
    """Rescale human retargeting points to the nominal hand size.

    A rig calibrates each operator: DexPilot's beta assumes one hand size
    (retargeting.md §3.10).

    Args:
        points: (B, T, npoint, 3) human retargeting points, m.
        relative: (B,) each operator's hand size relative to the nominal one.

    Returns:
        (B, T, npoint, 3) points of the nominal hand.
    """
    return points / relative[:, None, None, None]


def human_points(
    keypoints: np.ndarray, hand: RetargetHand, wrist_rot: np.ndarray | None = None
) -> np.ndarray:
    """Return the retargeting points of `hand` from human keypoints, in their operator frame.

    Args:
        keypoints: (..., 21, 3) human keypoints in any frame, m.
        hand: the target hand (its fingers choose which fingertips are read).
        wrist_rot: (..., 3, 3) or (3, 3) operator frame of the tracked wrist in the
            keypoints' frame, where the tracker reports the wrist's pose (the one the
            robot's wrist follows); None estimates it from keypoints 0, 5, 9 and 13.
            Estimated, it turns keypoint noise into a rotation of every fingertip about
            the wrist: 0.3 mm on the 2 cm baseline from the ring's to the index's base
            is about 1 degree, 2 mm at a robot fingertip.

    Returns:
        (..., npoint, 3) wrist (the origin) and fingertips in the human operator frame, m.

    """
    rot = operator_frame(keypoints) if wrist_rot is None else wrist_rot  # (..., 3, 3)
    index = [0] + [finger_keypoints(f)[3] for f in hand.fingers]
    rel = keypoints[..., index, :] - keypoints[..., :1, :]
    return np.einsum("...pi,...ij->...pj", rel, np.broadcast_to(rot, (*rel.shape[:-2], 3, 3)))
