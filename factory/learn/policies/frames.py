"""Poses in the object's table frame: the same grasp anywhere on the table is the same input.

A `TableFrame` sits at the tracked object's position in the table plane, turned by the
object's heading about the world z axis (the table normal). Its z axis stays the world's
and its origin stays at world height zero, so heights above the table and the lift
direction are kept while the object's table position and yaw drop out: a hand pose, a
wrist target or an object pose expressed in it is the same wherever on the table, and at
whatever yaw, the same grasp happens.

The heading is the direction, in the table plane, of the first of the object's own axes
(x, then y, then z) that lies within about 45 deg of horizontal (else the most horizontal
one). The axis an object's rest pose leaves horizontal does not change with its yaw, so
the heading is consistent within a rest pose and turns with the object.

Orientations are expressed as the first two columns of their rotation matrix (the "6D"
representation of Zhou et al., 2019): continuous and unique, where a quaternion's sign and
a heading's wrap-around would make the same pose two different numbers. Every function is
batched over any leading dimensions.
"""

from __future__ import annotations

from dataclasses import dataclass

import torch
import torch.nn.functional as F  # noqa: N812 (torch's convention)

HORIZONTAL = 0.7  # an axis whose table-plane part is this long (cos 45 deg) gives the heading


def quat_to_mat(quat: torch.Tensor) -> torch.Tensor:
    """Return rotation matrices (..., 3, 3) of quaternions (..., 4) wxyz (normalised first)."""
    w, x, y, z = F.normalize(quat, dim=-1).unbind(-1)
    rows = (
        (1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)),
        (2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)),
        (2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)),
    )
    return torch.stack([torch.stack(r, dim=-1) for r in rows], dim=-2)


def mat_to_quat(mat: torch.Tensor) -> torch.Tensor:
    """Return unit quaternions (..., 4) wxyz of rotation matrices (..., 3, 3).

    Of the four closed forms (each divides by one component), the one dividing by the
    largest component is taken, so no division is near zero.
    """
    m = mat.flatten(-2)
    m00, m01, m02, m10, m11, m12, m20, m21, m22 = m.unbind(-1)
    size = torch.sqrt(
        torch.stack(
            [1 + m00 + m11 + m22, 1 + m00 - m11 - m22, 1 - m00 + m11 - m22, 1 - m00 - m11 + m22],
            dim=-1,
        ).clamp(min=0.0)
    )  # (..., 4): 2 |w|, 2 |x|, 2 |y|, 2 |z|
    candidates = torch.stack(
        [
            torch.stack([size[..., 0] ** 2, m21 - m12, m02 - m20, m10 - m01], dim=-1),
            torch.stack([m21 - m12, size[..., 1] ** 2, m10 + m01, m02 + m20], dim=-1),
            torch.stack([m02 - m20, m10 + m01, size[..., 2] ** 2, m12 + m21], dim=-1),
            torch.stack([m10 - m01, m20 + m02, m21 + m12, size[..., 3] ** 2], dim=-1),
        ],
        dim=-2,
    ) / (2 * size[..., None].clamp(min=0.1))  # (..., 4 forms, 4)
    best = size.argmax(-1, keepdim=True)[..., None].expand(*size.shape[:-1], 1, 4)
    return F.normalize(candidates.gather(-2, best).squeeze(-2), dim=-1)


def mat_to_6d(mat: torch.Tensor) -> torch.Tensor:
    """Return the first two columns (..., 6) of rotation matrices (..., 3, 3)."""
    return torch.cat([mat[..., :, 0], mat[..., :, 1]], dim=-1)


def mat_from_6d(six: torch.Tensor) -> torch.Tensor:
    """Return the rotation matrices (..., 3, 3) nearest two regressed columns (..., 6).

    Gram-Schmidt: the first column normalised, the second made orthogonal to it.
    """
    a = F.normalize(six[..., :3], dim=-1)
    b = F.normalize(six[..., 3:] - (a * six[..., 3:]).sum(-1, keepdim=True) * a, dim=-1)
    return torch.stack([a, b, torch.linalg.cross(a, b)], dim=-1)


def heading(quat: torch.Tensor) -> torch.Tensor:
    """Return the heading (...,) about world z of objects at orientations (..., 4) wxyz, rad."""
    axes = quat_to_mat(quat)  # (..., 3, 3), columns: the object's axes in the world
    flat = axes[..., :2, :].norm(dim=-2)  # (..., 3) length of each axis in the table plane
    first = (flat > HORIZONTAL).to(torch.int8).argmax(-1)  # the first such axis (argmax: first)
    choice = torch.where((flat > HORIZONTAL).any(-1), first, flat.argmax(-1))
    axis = axes.gather(-1, choice[..., None, None].expand(*choice.shape, 3, 1))[..., 0]
    return torch.atan2(axis[..., 1], axis[..., 0])


def yaw_mat(yaw: torch.Tensor) -> torch.Tensor:
    """Return rotations (..., 3, 3) about world z by `yaw` (...,), rad."""
    c, s = torch.cos(yaw), torch.sin(yaw)
    zero, one = torch.zeros_like(yaw), torch.ones_like(yaw)
    rows = ((c, -s, zero), (s, c, zero), (zero, zero, one))
    return torch.stack([torch.stack(r, dim=-1) for r in rows], dim=-2)


@dataclass(frozen=True)
class TableFrame:
    """An object-centred frame on the table, one per batch element.

    Attributes:
        origin: (B, 3) the object's table-plane position, at world height zero.
        rot: (B, 3, 3) the frame's axes in the world (a rotation about z by the heading).
    """

    origin: torch.Tensor
    rot: torch.Tensor

    def pose_in(self, pose: torch.Tensor) -> torch.Tensor:
        """World poses (B, T, 7) xyz + quat wxyz -> frame poses (B, T, 9): xyz then 6D."""
        inv = self.rot.transpose(-1, -2)[:, None]  # (B, 1, 3, 3)
        pos = (inv @ (pose[..., :3] - self.origin[:, None])[..., None])[..., 0]
        return torch.cat([pos, mat_to_6d(inv @ quat_to_mat(pose[..., 3:7]))], dim=-1)

    def pose_out(self, local: torch.Tensor) -> torch.Tensor:
        """Frame poses (B, T, 9) xyz then 6D -> world poses (B, T, 7) xyz + quat wxyz."""
        rot = self.rot[:, None]  # (B, 1, 3, 3)
        pos = (rot @ local[..., :3, None])[..., 0] + self.origin[:, None]
        return torch.cat([pos, mat_to_quat(rot @ mat_from_6d(local[..., 3:9]))], dim=-1)


def table_frame(object_pose: torch.Tensor) -> TableFrame:
    """Return the table frame (batch B) of tracked object poses (B, 7) xyz + quat wxyz."""
    origin = torch.cat([object_pose[:, :2], torch.zeros_like(object_pose[:, 2:3])], dim=-1)
    return TableFrame(origin=origin, rot=yaw_mat(heading(object_pose[:, 3:7])))
