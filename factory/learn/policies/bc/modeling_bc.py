"""`bc`: K steps of observations -> hourglass MLP -> an H-step chunk of actions.

Per step, the features are the hand state (root pose and joint positions), one small
MLP's features per fingertip taxel grid, the tracked object pose and a small CNN's image
features, as configured; the K steps' features are concatenated (DexScrew's layout) and
an MLP that narrows to a bottleneck and widens again maps them to H x na normalised
actions. The loss is the mean squared error over the chunk's real (unpadded) actions.

In the `object` frame (the default) the hand root poses, the object poses and the wrist
targets enter and leave the network in the table frame of the window's latest tracked
object pose (`factory.learn.policies.frames`): positions over `frame_scale`, orientations
as 6D rotations, the joints normalised by the dataset's statistics as in the `world`
frame. The predicted chunk is taken back to world poses before it is executed.
"""

from __future__ import annotations

import math
from typing import Any

import torch
import torch.nn.functional as F  # noqa: N812 (torch's convention)
from torch import nn

from factory.dataset import features
from factory.learn.policies.bc.configuration_bc import BCConfig
from factory.learn.policies.bc.processor_bc import make_bc_processors
from factory.learn.policies.chunking import History, make_executor
from factory.learn.policies.frames import TableFrame, quat_to_mat, table_frame
from factory.learn.policies.pretrained import FeatureSpec, Policy

POS = slice(0, 3)  # the wrist target's position within an action, and the root's in a state
QUAT = slice(3, 7)  # the wrist target's orientation within an action (wxyz)
POSE = slice(0, 7)  # a recorded pose: xyz then quaternion wxyz
LOCAL = 9  # a pose in the object frame: xyz then a 6D rotation


class FingertipEncoders(nn.Module):
    """One two-layer MLP per fingertip over its flattened taxel grid (batched, no loop)."""

    def __init__(self, nfinger: int, nin: int, hidden: int, nout: int):
        super().__init__()
        self.w1 = nn.Parameter(torch.empty(nfinger, nin, hidden))
        self.b1 = nn.Parameter(torch.zeros(nfinger, hidden))
        self.w2 = nn.Parameter(torch.empty(nfinger, hidden, nout))
        self.b2 = nn.Parameter(torch.zeros(nfinger, nout))
        for w in (self.w1, self.w2):
            nn.init.uniform_(w, -1 / math.sqrt(w.shape[1]), 1 / math.sqrt(w.shape[1]))

    def forward(self, tactile: torch.Tensor) -> torch.Tensor:
        """(B, K, F, H, W, 3) normalised taxels -> (B, K, F * nout) features."""
        x = tactile.flatten(3)  # (B, K, F, H*W*3)
        x = F.relu(torch.einsum("bkfi,fih->bkfh", x, self.w1) + self.b1)  # (B, K, F, hidden)
        x = torch.einsum("bkfh,fho->bkfo", x, self.w2) + self.b2  # (B, K, F, nout)
        return x.flatten(2)


class ImageEncoder(nn.Module):
    """A small CNN: (B, K, 3, h, w) images in [0, 1] -> (B, K, nout) features."""

    def __init__(self, nout: int):
        super().__init__()
        self.net = nn.Sequential(
            nn.Conv2d(3, 16, 5, stride=2, padding=2),
            nn.ReLU(),
            nn.Conv2d(16, 32, 3, stride=2, padding=1),
            nn.ReLU(),
            nn.AdaptiveAvgPool2d(1),
            nn.Flatten(),
            nn.Linear(32, nout),
        )

    def forward(self, images: torch.Tensor) -> torch.Tensor:
        """Encode every step's image."""
        b, k = images.shape[:2]
        return self.net(images.flatten(0, 1)).view(b, k, -1)


class BCPolicy(Policy):
    """DexScrew-style behaviour cloning with action chunks."""

    config_class = BCConfig

    def __init__(self, config: BCConfig, spec: FeatureSpec):
        super().__init__(config, spec)
        self.normalize, self.unnormalize = make_bc_processors(config, spec)
        grow = LOCAL - POSE.stop if config.frame == "object" else 0  # per pose, 6D for a quat
        per_step = spec.shapes[features.OBS_STATE][0] + grow
        self.tactile = None
        if config.use_tactile:
            nfinger, *grid = spec.shapes[features.OBS_TACTILE]
            self.tactile = FingertipEncoders(
                nfinger, math.prod(grid), config.tactile_hidden, config.tactile_dim
            )
            per_step += nfinger * config.tactile_dim
        if config.use_object_pose:
            per_step += spec.shapes[features.OBS_ENV_STATE][0] + grow
        if config.use_object_box:
            per_step += spec.shapes[features.OBS_OBJECT_BOX][0]
        self.image = None
        if config.camera:
            self.image = ImageEncoder(config.image_dim)
            per_step += config.image_dim
        self.action_dim = spec.shapes[features.ACTION][0] + grow  # the network's output
        widths = (config.window * per_step, *config.hidden_dims)
        layers: list[nn.Module] = []
        for a, b in zip(widths[:-1], widths[1:], strict=True):
            layers += [nn.Linear(a, b), nn.ReLU()]
            if config.dropout:
                layers.append(nn.Dropout(config.dropout))
        layers.append(nn.Linear(widths[-1], config.horizon * self.action_dim))
        self.mlp = nn.Sequential(*layers)
        self._history = History(config.history, config.first_step)
        self._executor = make_executor(
            config.chunk_execution, config.n_action_steps, config.ensemble_coeff
        )

    def _chunk(self, batch: dict[str, Any]) -> torch.Tensor:
        """Normalised (B, K, ...) observations -> (B, H, na) normalised actions."""
        parts = [batch[features.OBS_STATE]]  # (B, K, 7 + n)
        if self.tactile is not None:
            parts.append(self.tactile(batch[features.OBS_TACTILE]))  # (B, K, F * dim)
        if self.config.use_object_pose:
            parts.append(batch[features.OBS_ENV_STATE])  # (B, K, 7), object frame (B, K, 9)
        if self.config.use_object_box:
            parts.append(batch[features.OBS_OBJECT_BOX])  # (B, K, 6)
        if self.image is not None:
            parts.append(self.image(batch[features.OBS_IMAGES + self.config.camera]))
        x = torch.cat(parts, dim=-1).flatten(1)  # (B, K * D)
        return self.mlp(x).view(len(x), self.config.horizon, self.action_dim)

    def forward(self, batch: dict[str, Any]) -> tuple[torch.Tensor, dict[str, float]]:
        """L2 loss of the predicted chunk against the recorded one, padding left out.

        Batch keys (recorded units, as `Dataset.torch(normalize=False)` gives them):
            `observation.state` (B, K, 7 + n), `observation.tactile` (B, K, F, H, W, 3),
            `observation.environment_state` (B, K, 7), `observation.images.<cam>`
            (B, K, 3, h, w), `action` (B, H, na), `action_is_pad` (B, H).
        """
        batch, _ = self._inputs(batch)
        target = batch[features.ACTION]  # (B, H, na)
        error = (self._chunk(batch) - target) ** 2  # (B, H, na)
        real = (~batch[features.ACTION_IS_PAD]).to(error.dtype)  # (B, H)
        loss = (error.mean(-1) * real).sum() / real.sum().clamp(min=1.0)
        return loss, {"l2": float(loss.detach())}

    @torch.no_grad()
    def predict_action_chunk(self, batch: dict[str, Any]) -> torch.Tensor:
        """(B, K, ...) observations in recorded units -> (B, H, na) actions in recorded units."""
        inputs, frame = self._inputs(batch)
        chunk = self._chunk(inputs)
        if frame is not None:
            return _hemisphere(self._world_actions(chunk, frame), batch)
        actions = self.unnormalize({features.ACTION: chunk})[features.ACTION]
        if self.config.relative_wrist:
            position = chunk[..., POS] * self.config.relative_scale + _root(batch)
            actions = torch.cat([position, actions[..., 3:]], dim=-1)
        return _unit_quat(actions)

    def _inputs(self, batch: dict[str, Any]) -> tuple[dict[str, Any], TableFrame | None]:
        """Recorded-unit batch -> (the network's normalised inputs and targets, the frame).

        The `object` frame's poses replace the normalised world poses (see the module); the
        frame is None in the `world` frame.
        """
        out = self.normalize(batch)
        frame = None
        if self.config.frame == "object":
            frame = table_frame(batch[features.OBS_ENV_STATE][:, -1])
        if self.config.use_object_box:
            out[features.OBS_OBJECT_BOX] = self._box(batch, frame)
        if frame is None:
            if self.config.relative_wrist and features.ACTION in batch:
                offset = batch[features.ACTION][..., POS] - _root(batch)  # (B, H, 3)
                scaled = offset / self.config.relative_scale
                out[features.ACTION] = torch.cat([scaled, out[features.ACTION][..., 3:]], dim=-1)
            return out, None
        for key in (features.OBS_STATE, features.OBS_ENV_STATE, features.ACTION):
            if key in batch:
                out[key] = torch.cat(
                    [self._local(frame, batch[key]), out[key][..., POSE.stop :]], dim=-1
                )
        return out, frame

    def _box(self, batch: dict[str, Any], frame: TableFrame | None) -> torch.Tensor:
        """The scaled bounding boxes (B, K, 6), their centres turned into the table frame."""
        box = batch[features.OBS_OBJECT_BOX]
        centre = box[..., :3]
        if frame is not None:  # object frame -> world -> table frame, per step's object pose
            turn = frame.rot.transpose(-1, -2)[:, None] @ quat_to_mat(
                batch[features.OBS_ENV_STATE][..., QUAT]
            )
            centre = (turn @ centre[..., None])[..., 0]
        return torch.cat([centre, box[..., 3:]], dim=-1) / self.config.frame_scale

    def _local(self, frame: TableFrame, values: torch.Tensor) -> torch.Tensor:
        """The poses (first 7 columns) of (B, T, 7 + m) values in the scaled object frame."""
        local = frame.pose_in(values[..., POSE])
        return torch.cat([local[..., :3] / self.config.frame_scale, local[..., 3:]], dim=-1)

    def _world_actions(self, chunk: torch.Tensor, frame: TableFrame) -> torch.Tensor:
        """(B, H, 9 + n) normalised object-frame outputs -> (B, H, 7 + n) recorded actions."""
        local = torch.cat([chunk[..., :3] * self.config.frame_scale, chunk[..., 3:LOCAL]], dim=-1)
        joints = torch.cat([chunk.new_zeros(*chunk.shape[:-1], 7), chunk[..., LOCAL:]], dim=-1)
        joints = self.unnormalize({features.ACTION: joints})[features.ACTION][..., 7:]
        return torch.cat([frame.pose_out(local), joints], dim=-1)

    @torch.no_grad()
    def select_action(self, observation: dict[str, torch.Tensor]) -> torch.Tensor:
        """One step's (B, ...) observations -> the (B, na) action to execute now."""
        window = self._history.add(observation)
        if self._executor.needs_chunk():
            self._executor.push(self.predict_action_chunk(window))
        return _unit_quat(self._executor.pop())  # an ensemble's mean quaternion is not unit

    def reset(self) -> None:
        """Start a new episode."""
        self._history.reset()
        self._executor.reset()


def _unit_quat(actions: torch.Tensor) -> torch.Tensor:
    """Return actions with the wrist target's quaternion scaled to unit length."""
    return _with_quat(actions, F.normalize(actions[..., QUAT], dim=-1))  # regressed: not unit


def _hemisphere(actions: torch.Tensor, batch: dict[str, Any]) -> torch.Tensor:
    """Return actions with wrist quaternions in the latest hand root quaternion's hemisphere.

    q and -q are one rotation, but the chunks an ensemble averages must agree on the sign.
    """
    root = batch[features.OBS_STATE][:, -1:, QUAT]  # (B, 1, 4)
    sign = torch.where((actions[..., QUAT] * root).sum(-1, keepdim=True) < 0, -1.0, 1.0)
    return _with_quat(actions, sign * actions[..., QUAT])


def _with_quat(actions: torch.Tensor, quat: torch.Tensor) -> torch.Tensor:
    """Return actions with the wrist target's quaternion replaced by `quat`."""
    return torch.cat([actions[..., : QUAT.start], quat, actions[..., QUAT.stop :]], dim=-1)


def _root(batch: dict[str, Any]) -> torch.Tensor:
    """Return the latest hand root position (B, 1, 3) of a batch in recorded units."""
    return batch[features.OBS_STATE][:, -1:, POS]
