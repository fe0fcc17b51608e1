"""Config of `bc`: DexScrew's tactile behaviour cloning (policies.md Part 1).

The last K = 5 steps of proprioception and fingertip tactile features, concatenated and
passed through an hourglass MLP, give an H = 16 chunk of actions in the recorded action
space (wrist target then joint targets), trained by L2 regression on successful episodes.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

from factory.dataset import topics
from factory.learn.policies.config import PolicyConfig


@PolicyConfig.register_subclass("bc")
@dataclass(frozen=True, kw_only=True)
class BCConfig(PolicyConfig):
    """Behaviour cloning with an hourglass MLP over K steps of observations.

    Args:
        history: K (DexScrew: 5).
        horizon: H (DexScrew: 16).
        use_tactile: read the fingertip taxel grids (`tactile`), one small encoder per
            fingertip.
        use_object_pose: read the tracked object pose (`object_pose`), as a rig with an
            object tracker has.
        use_object_box: read the tracked object's bounding box (`object_box`: centre in
            the object's frame and half-extents, scaled by `frame_scale`; in the `object`
            frame the centre is turned into the table frame), the one cue of its shape
            and size a tracker gives.
        camera: read this camera's RGB image (`rgb_<camera>`); empty reads none.
        tactile_hidden: hidden width of each fingertip encoder.
        tactile_dim: features per fingertip.
        image_dim: features of the image encoder.
        hidden_dims: widths of the hourglass MLP (wide, bottleneck, wide).
        dropout: dropout after each hidden layer of the MLP.
        frame: where the hand root pose, the wrist targets and the object pose are
            expressed. `object` (default): in the table frame of the tracked object at the
            window's latest step (its table-plane position, its heading about the table
            normal; `factory.learn.policies.frames`), positions scaled by `frame_scale`
            and orientations as 6D rotations, so the same grasp at any table position and
            yaw is the same input and output (predictions go back to the world for
            execution). `world`: recorded world poses normalised by the dataset's
            statistics.
        frame_scale: the normalisation scale of the `object` frame's positions and of the
            bounding box, m.
        relative_wrist: `world` frame: predict the wrist target positions as offsets
            from the latest hand root position (scaled by `relative_scale`) instead of
            world positions.
        relative_scale: the offsets' normalisation scale, m.
    """

    history: int = 5
    horizon: int = 16

    # Inputs.
    use_tactile: bool = True
    use_object_pose: bool = True
    use_object_box: bool = False
    camera: str = ""
    # Architecture.
    tactile_hidden: int = 64
    tactile_dim: int = 16
    image_dim: int = 32
    hidden_dims: tuple[int, ...] = (512, 128, 512)
    dropout: float = 0.0
    frame: Literal["object", "world"] = "object"
    frame_scale: float = 0.1
    relative_wrist: bool = False
    relative_scale: float = 0.05

    def __post_init__(self):
        super().__post_init__()
        if not self.hidden_dims or any(w < 1 for w in self.hidden_dims):
            raise ValueError(f"hidden_dims: got {list(self.hidden_dims)} (expected widths >= 1)")
        if self.frame not in ("object", "world"):
            raise ValueError(f"frame: got {self.frame!r} (expected 'object' or 'world')")
        if self.frame == "object" and self.relative_wrist:
            raise ValueError(
                "relative_wrist: only with frame: world (the object frame is relative)"
            )
        if not self.frame_scale > 0:
            raise ValueError(f"frame_scale: got {self.frame_scale} (expected > 0, m)")
        if not self.relative_scale > 0:
            raise ValueError(f"relative_scale: got {self.relative_scale} (expected > 0, m)")
        if not 0.0 <= self.dropout < 1.0:
            raise ValueError(f"dropout: got {self.dropout} (expected 0 <= dropout < 1)")

    @property
    def obs_keys(self) -> tuple[str, ...]:
        """Joint state always; tactile, object pose and a camera as configured.

        The object frame reads the object pose even where it is no input feature.
        """
        keys = [topics.QPOS]
        if self.use_tactile:
            keys.append(topics.TACTILE_KEY)
        if self.use_object_pose or self.frame == "object":
            keys.append(topics.OBJECT_POSE)
        if self.use_object_box:
            keys.append(topics.OBJECT_BOX)
        if self.camera:
            keys.append(topics.RGB_PREFIX + self.camera)
        return tuple(keys)
