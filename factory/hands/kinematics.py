"""Batched, differentiable forward kinematics of a hand in Warp (cpu and cuda).

FK walks the body tree one depth level per launch (`dim = (B, nbody_in_level)`), each launch
reading the parent poses the previous launch wrote, as `mujoco_warp`'s `kinematics` does. Every
pose element is written exactly once, so `wp.Tape` differentiates through the whole chain.

Quaternions: qpos and numpy are wxyz; inside Warp they are `wp.quat` (xyzw). `forward` returns
`wp.quat` arrays; `forward_numpy` returns wxyz numpy.
"""

from __future__ import annotations

import functools
import logging

import numpy as np
import warp as wp

from factory.hands.types import HandModel, JointType

logger = logging.getLogger(__name__)

_HINGE = wp.constant(int(JointType.HINGE))


@wp.func
def transform_point(xpos: wp.vec3, xquat: wp.quat, local: wp.vec3) -> wp.vec3:
    """Map a point from a body frame (pose `xpos`, `xquat` xyzw) to the world."""
    return xpos + wp.quat_rotate(xquat, local)


@wp.func
def qpos_root_pos(qpos: wp.array2d(dtype=float), worldid: int) -> wp.vec3:
    """Return the root position `qpos[worldid, 0:3]`."""
    return wp.vec3(qpos[worldid, 0], qpos[worldid, 1], qpos[worldid, 2])


@wp.func
def qpos_root_quat(qpos: wp.array2d(dtype=float), worldid: int) -> wp.quat:
    """Return the normalised root orientation `qpos[worldid, 3:7]` (wxyz) as a `wp.quat` (xyzw)."""
    q = wp.quat(qpos[worldid, 4], qpos[worldid, 5], qpos[worldid, 6], qpos[worldid, 3])
    return wp.normalize(q)


@wp.kernel
def _root(
    # In:
    qpos_in: wp.array2d(dtype=float),
    # Out:
    xpos_out: wp.array2d(dtype=wp.vec3),
    xquat_out: wp.array2d(dtype=wp.quat),
):
    worldid = wp.tid()
    xpos_out[worldid, 0] = qpos_root_pos(qpos_in, worldid)
    xquat_out[worldid, 0] = qpos_root_quat(qpos_in, worldid)


@functools.cache
def _level_kernel(maxjnt: int) -> wp.Kernel:
    """Return the per-level FK kernel unrolled for bodies with at most `maxjnt` joints."""

    @wp.kernel(module="unique")
    def _level(
        # Model:
        level_bodyid: wp.array(dtype=int),
        body_parentid: wp.array(dtype=int),
        body_pos: wp.array(dtype=wp.vec3),
        body_quat: wp.array(dtype=wp.quat),
        body_jntadr: wp.array(dtype=int),
        body_jntnum: wp.array(dtype=int),
        jnt_type: wp.array(dtype=int),
        jnt_axis: wp.array(dtype=wp.vec3),
        jnt_pos: wp.array(dtype=wp.vec3),
        # In:
        qpos_in: wp.array2d(dtype=float),
        xpos_in: wp.array2d(dtype=wp.vec3),
        xquat_in: wp.array2d(dtype=wp.quat),
        # Out:
        xpos_out: wp.array2d(dtype=wp.vec3),
        xquat_out: wp.array2d(dtype=wp.quat),
    ):
        worldid, nodeid = wp.tid()
        bodyid = level_bodyid[nodeid]
        parentid = body_parentid[bodyid]
        ppos = xpos_in[worldid, parentid]
        pquat = xquat_in[worldid, parentid]
        pos = ppos + wp.quat_rotate(pquat, body_pos[bodyid])
        quat = pquat * body_quat[bodyid]
        for k in range(wp.static(maxjnt)):
            if k < body_jntnum[bodyid]:
                jntid = body_jntadr[bodyid] + k
                value = qpos_in[worldid, 7 + jntid]
                if jnt_type[jntid] == _HINGE:
                    anchor = pos + wp.quat_rotate(quat, jnt_pos[jntid])
                    quat = quat * wp.quat_from_axis_angle(jnt_axis[jntid], value)
                    pos = anchor - wp.quat_rotate(quat, jnt_pos[jntid])
                else:
                    pos = pos + wp.quat_rotate(quat, jnt_axis[jntid]) * value
        xpos_out[worldid, bodyid] = pos
        xquat_out[worldid, bodyid] = wp.normalize(quat)

    return _level


@wp.kernel
def _transform_points(
    # Model:
    point_bodyid: wp.array(dtype=int),
    point_local: wp.array(dtype=wp.vec3),
    # In:
    xpos_in: wp.array2d(dtype=wp.vec3),
    xquat_in: wp.array2d(dtype=wp.quat),
    # Out:
    point_out: wp.array2d(dtype=wp.vec3),
):
    worldid, pointid = wp.tid()
    bodyid = point_bodyid[pointid]
    point_out[worldid, pointid] = transform_point(
        xpos_in[worldid, bodyid], xquat_in[worldid, bodyid], point_local[pointid]
    )


@wp.kernel
def _transform_points_batched(
    # In:
    point_bodyid_in: wp.array2d(dtype=int),
    point_local_in: wp.array2d(dtype=wp.vec3),
    xpos_in: wp.array2d(dtype=wp.vec3),
    xquat_in: wp.array2d(dtype=wp.quat),
    # Out:
    point_out: wp.array2d(dtype=wp.vec3),
):
    worldid, pointid = wp.tid()
    bodyid = point_bodyid_in[worldid, pointid]
    point_out[worldid, pointid] = transform_point(
        xpos_in[worldid, bodyid], xquat_in[worldid, bodyid], point_local_in[worldid, pointid]
    )


def wxyz_to_xyzw(quat: np.ndarray) -> np.ndarray:
    """Reorder (..., 4) quaternions from wxyz (files, numpy) to xyzw (`wp.quat`)."""
    return np.concatenate([quat[..., 1:4], quat[..., 0:1]], axis=-1)


def xyzw_to_wxyz(quat: np.ndarray) -> np.ndarray:
    """Reorder (..., 4) quaternions from xyzw (`wp.quat`) to wxyz (files, numpy)."""
    return np.concatenate([quat[..., 3:4], quat[..., 0:3]], axis=-1)


class HandKinematics:
    """Forward kinematics of one hand on one Warp device; the tree is uploaded once.

    Args:
        model: the hand.
        device: Warp device (`"cpu"`, `"cuda"`, `"cuda:0"`).
    """

    def __init__(self, model: HandModel, device: str | None = "cpu"):
        self.model = model
        self.device = wp.get_device(device)
        d = self.device
        self.nbody = model.nbody
        self.nq = model.nq
        self.body_parentid = wp.array(model.body_parentid.astype(np.int32), dtype=int, device=d)
        self.body_pos = wp.array(model.body_pos.astype(np.float32), dtype=wp.vec3, device=d)
        self.body_quat = wp.array(
            wxyz_to_xyzw(model.body_quat).astype(np.float32), dtype=wp.quat, device=d
        )
        self.body_jntadr = wp.array(model.body_jntadr.astype(np.int32), dtype=int, device=d)
        self.body_jntnum = wp.array(model.body_jntnum.astype(np.int32), dtype=int, device=d)
        njnt = max(model.njnt, 1)  # Warp arrays may not be empty; unused when njnt == 0
        self.jnt_type = wp.array(
            np.resize(model.jnt_type.astype(np.int32), njnt), dtype=int, device=d
        )
        self.jnt_axis = wp.array(
            np.resize(model.jnt_axis.astype(np.float32), (njnt, 3)), dtype=wp.vec3, device=d
        )
        self.jnt_pos = wp.array(
            np.resize(model.jnt_pos.astype(np.float32), (njnt, 3)), dtype=wp.vec3, device=d
        )
        self.levels = [
            wp.array(level.astype(np.int32), dtype=int, device=d) for level in model.body_levels[1:]
        ]
        self._level = _level_kernel(int(model.body_jntnum.max(initial=0)))

    def forward(
        self,
        qpos: wp.array,
        xpos_out: wp.array | None = None,
        xquat_out: wp.array | None = None,
    ) -> tuple[wp.array, wp.array]:
        """Compute every body's world pose.

        Args:
            qpos: (B, nq) float32 `[root xyz, root quat wxyz, joints]` on this device.
            xpos_out: optional (B, nbody) `wp.vec3` output to fill.
            xquat_out: optional (B, nbody) `wp.quat` (xyzw) output to fill.

        Returns:
            `(xpos, xquat)`: (B, nbody) `wp.vec3` world positions (m) and (B, nbody) `wp.quat`
            world orientations (xyzw). New arrays have `requires_grad` when `qpos` has it.

        Pass outputs allocated with `requires_grad=True` to differentiate through them.

        Raises:
            ValueError: `qpos` has the wrong shape or dtype.
        """
        if qpos.ndim != 2 or qpos.shape[1] != self.nq:
            raise ValueError(f"qpos has shape {qpos.shape} (expected (B, {self.nq}))")
        if qpos.dtype != wp.float32:
            raise ValueError(f"qpos has dtype {qpos.dtype.__name__} (expected float32)")
        nworld = qpos.shape[0]
        grad = qpos.requires_grad
        if xpos_out is None:
            xpos_out = wp.empty(
                (nworld, self.nbody), dtype=wp.vec3, device=self.device, requires_grad=grad
            )
        if xquat_out is None:
            xquat_out = wp.empty(
                (nworld, self.nbody), dtype=wp.quat, device=self.device, requires_grad=grad
            )
        wp.launch(
            _root, dim=nworld, inputs=[qpos], outputs=[xpos_out, xquat_out], device=self.device
        )
        for level in self.levels:
            wp.launch(
                self._level,
                dim=(nworld, level.shape[0]),
                inputs=[
                    level,
                    self.body_parentid,
                    self.body_pos,
                    self.body_quat,
                    self.body_jntadr,
                    self.body_jntnum,
                    self.jnt_type,
                    self.jnt_axis,
                    self.jnt_pos,
                    qpos,
                    xpos_out,
                    xquat_out,
                ],
                outputs=[xpos_out, xquat_out],
                device=self.device,
            )
        return xpos_out, xquat_out

    def transform_points(
        self,
        xpos: wp.array,
        xquat: wp.array,
        body_ids: np.ndarray | wp.array,
        local_pts: np.ndarray | wp.array,
        out: wp.array | None = None,
    ) -> wp.array:
        """Map link-local points to the world (contact points, sphere centres, keypoints).

        Args:
            xpos: (B, nbody) `wp.vec3` from `forward`.
            xquat: (B, nbody) `wp.quat` from `forward`.
            body_ids: (m,) shared by the batch, or (B, m) per world; int body ids.
            local_pts: (m, 3) / (m,) `wp.vec3`, or (B, m, 3) / (B, m) `wp.vec3`; body-frame points.
            out: optional (B, m) `wp.vec3` output to fill.

        Returns:
            (B, m) `wp.vec3` world points, m; `requires_grad` when `xpos` has it.
        """
        d = self.device
        nworld = xpos.shape[0]
        if not isinstance(body_ids, wp.array):
            body_ids = wp.array(np.asarray(body_ids, dtype=np.int32), dtype=int, device=d)
        if not isinstance(local_pts, wp.array):
            local_pts = wp.array(np.asarray(local_pts, dtype=np.float32), dtype=wp.vec3, device=d)
        npoint = body_ids.shape[-1]
        if out is None:
            out = wp.empty(
                (nworld, npoint), dtype=wp.vec3, device=d, requires_grad=xpos.requires_grad
            )
        if npoint == 0:
            return out
        if body_ids.ndim == 1:
            wp.launch(
                _transform_points,
                dim=(nworld, npoint),
                inputs=[body_ids, local_pts, xpos, xquat],
                outputs=[out],
                device=d,
            )
        else:
            wp.launch(
                _transform_points_batched,
                dim=(nworld, npoint),
                inputs=[body_ids, local_pts, xpos, xquat],
                outputs=[out],
                device=d,
            )
        return out

    def forward_numpy(self, qpos: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Run `forward` on host arrays.

        Args:
            qpos: (B, nq) or (nq,) poses, wxyz root quaternion.

        Returns:
            `(xpos, xquat)`: (B, nbody, 3) m and (B, nbody, 4) wxyz (no batch axis when `qpos`
            had none).
        """
        qpos = np.asarray(qpos, dtype=np.float32)
        single = qpos.ndim == 1
        q = wp.array(np.atleast_2d(qpos), dtype=float, device=self.device)
        xpos, xquat = self.forward(q)
        pos = xpos.numpy().astype(np.float64)
        quat = xyzw_to_wxyz(xquat.numpy().astype(np.float64))
        return (pos[0], quat[0]) if single else (pos, quat)
