"""Extract a `HandModel` from the compiled floating-hand `mujoco.MjModel` and the pack annotation."""

from __future__ import annotations

import dataclasses
import logging

import mujoco
import numpy as np

from factory.hands.types import KEYPOINT_FINGERS, NKEYPOINT, HandModel, HandSpec, JointType

logger = logging.getLogger(__name__)

SOLID_GEOMS = (
    mujoco.mjtGeom.mjGEOM_SPHERE,
    mujoco.mjtGeom.mjGEOM_CAPSULE,
    mujoco.mjtGeom.mjGEOM_ELLIPSOID,
    mujoco.mjtGeom.mjGEOM_CYLINDER,
    mujoco.mjtGeom.mjGEOM_BOX,
    mujoco.mjtGeom.mjGEOM_MESH,
)
"""Collision geom types a hand link may use."""


def keypoint_index(finger: str, joint: int) -> int:
    """Return the MediaPipe index of `finger`'s `joint`-th keypoint (0 base ... 3 tip)."""
    return 1 + 4 * KEYPOINT_FINGERS.index(finger) + joint


def unsupported_joints(m: mujoco.MjModel) -> list[str]:
    """Return names of joints below the root of a floating-hand model that are not hinge/slide."""
    return [
        m.joint(j).name or f"#{j}"
        for j in range(1, m.njnt)
        if m.jnt_type[j] not in (JointType.HINGE, JointType.SLIDE)
    ]


def _levels(parentid: np.ndarray) -> tuple[np.ndarray, ...]:
    depth = np.zeros(len(parentid), dtype=np.int32)
    for bodyid in range(1, len(parentid)):  # parents precede children
        depth[bodyid] = depth[parentid[bodyid]] + 1
    return tuple(np.flatnonzero(depth == d).astype(np.int32) for d in range(depth.max() + 1))


def _geoms(m: mujoco.MjModel) -> dict[str, object]:
    ids = [
        g
        for g in range(m.ngeom)
        if m.geom_bodyid[g] > 0 and (m.geom_contype[g] or m.geom_conaffinity[g])
    ]
    mesh_index: dict[int, int] = {}
    verts, faces, meshid = [], [], []
    for g in ids:
        if m.geom_type[g] != mujoco.mjtGeom.mjGEOM_MESH:
            meshid.append(-1)
            continue
        dataid = int(m.geom_dataid[g])
        if dataid not in mesh_index:
            mesh_index[dataid] = len(verts)
            vadr, vnum = m.mesh_vertadr[dataid], m.mesh_vertnum[dataid]
            fadr, fnum = m.mesh_faceadr[dataid], m.mesh_facenum[dataid]
            verts.append(np.array(m.mesh_vert[vadr : vadr + vnum], dtype=np.float64))
            faces.append(np.array(m.mesh_face[fadr : fadr + fnum], dtype=np.int32))
        meshid.append(mesh_index[dataid])
    return {
        "ngeom": len(ids),
        "geom_bodyid": (m.geom_bodyid[ids] - 1).astype(np.int32),
        "geom_type": m.geom_type[ids].astype(np.int32),
        "geom_size": m.geom_size[ids].astype(np.float64).reshape(-1, 3),
        "geom_pos": m.geom_pos[ids].astype(np.float64).reshape(-1, 3),
        "geom_quat": m.geom_quat[ids].astype(np.float64).reshape(-1, 4),
        "geom_meshid": np.array(meshid, dtype=np.int32),
        "mesh_vert": tuple(verts),
        "mesh_face": tuple(faces),
    }


def _root_from_palm(
    m: mujoco.MjModel,
    init: np.ndarray,
    bodyid: int,
    pos: np.ndarray,
    approach: np.ndarray,
    thumb: np.ndarray,
) -> tuple[np.ndarray, np.ndarray]:
    """Return the root pose in the palm frame, with the hand at `init` (root at the origin)."""
    d = mujoco.MjData(m)
    d.qpos[:] = init
    mujoco.mj_kinematics(m, d)
    body_mat = d.xmat[bodyid + 1].reshape(3, 3)
    axes = np.stack([np.cross(thumb, approach), thumb, approach], axis=1)  # palm axes, body frame
    palm_mat = body_mat @ axes
    palm_pos = d.xpos[bodyid + 1] + body_mat @ pos
    quat = np.empty(4)
    mujoco.mju_mat2Quat(quat, palm_mat.T.flatten())
    return -palm_mat.T @ palm_pos, quat


def extract_model(m: mujoco.MjModel, spec: HandSpec) -> HandModel:
    """Build the `HandModel` of a floating hand (no collision spheres yet).

    Args:
        m: compiled floating-hand model (`factory.hands.mjcf.floating_spec`): body 1 is the root,
            joint 0 its freejoint, every other joint a hinge or slide.
        spec: the pack annotation; every name in it exists in `m` (checked by `pack.py`).

    Returns:
        The model with `nsphere == 0`; contact normals are those given in the YAML (zeros where
        none was given, for `pack.py` to fill from the surface).
    """
    nbody = m.nbody - 1
    names = tuple(m.body(b).name for b in range(1, m.nbody))
    parentid = (m.body_parentid[1:] - 1).astype(np.int32)
    parentid[0] = -1
    body_pos = m.body_pos[1:].astype(np.float64)
    body_quat = m.body_quat[1:].astype(np.float64)
    body_pos[0], body_quat[0] = 0.0, (1.0, 0.0, 0.0, 0.0)
    jntnum = m.body_jntnum[1:].astype(np.int32)
    jntadr = np.where(jntnum > 0, m.body_jntadr[1:] - 1, -1).astype(np.int32)
    jntnum[0], jntadr[0] = 0, -1  # the root's freejoint lives in qpos[:7]

    njnt = m.njnt - 1
    jnt_names = tuple(m.joint(j).name for j in range(1, m.njnt))
    limited = m.jnt_limited[1:].astype(bool)
    jnt_range = np.where(limited[:, None], m.jnt_range[1:], [-np.inf, np.inf]).astype(np.float64)
    body_of = {name: i for i, name in enumerate(names)}

    finger_names = tuple(f.name for f in spec.fingers)
    contact_bodyid, contact_pos, contact_normal, contact_fingerid = [], [], [], []
    for fingerid, finger in enumerate(spec.fingers):
        for point in finger.contact_points:
            contact_bodyid.append(body_of[point.body])
            contact_pos.append(point.pos)
            contact_normal.append(point.normal if point.normal is not None else (0.0, 0.0, 0.0))
            contact_fingerid.append(fingerid)
    normal = np.array(contact_normal, dtype=np.float64).reshape(-1, 3)
    norm = np.linalg.norm(normal, axis=1, keepdims=True)
    normal = np.divide(normal, norm, out=np.zeros_like(normal), where=norm > 0)

    keypoint_bodyid = np.zeros(NKEYPOINT, dtype=np.int32)
    keypoint_pos = np.zeros((NKEYPOINT, 3))
    keypoint_valid = np.zeros(NKEYPOINT, dtype=bool)
    for index, keypoint in spec.keypoints.items():
        keypoint_bodyid[index] = body_of[keypoint.body]
        keypoint_pos[index] = keypoint.pos
        keypoint_valid[index] = True

    init = np.zeros(7 + njnt)
    init[3] = 1.0
    for j, name in enumerate(jnt_names):
        low, high = jnt_range[j]
        init[7 + j] = spec.init_qpos.get(name, float(np.clip(0.0, low, high)))

    palm_bodyid = body_of[spec.palm.body]
    palm_pos = np.asarray(spec.palm.pos, dtype=np.float64)
    palm_approach = np.asarray(spec.palm.approach, dtype=np.float64)
    palm_thumb = np.asarray(spec.palm.thumb, dtype=np.float64)
    palm_thumb = palm_thumb - palm_approach * (palm_thumb @ palm_approach)
    palm_thumb /= np.linalg.norm(palm_thumb)
    if spec.root_from_palm is None:
        rfp_pos, rfp_quat = _root_from_palm(
            m, init, palm_bodyid, palm_pos, palm_approach, palm_thumb
        )
    else:
        rfp_pos = np.asarray(spec.root_from_palm.pos, dtype=np.float64)
        rfp_quat = np.asarray(spec.root_from_palm.quat, dtype=np.float64)
    model = HandModel(
        nbody=nbody,
        body_names=names,
        body_parentid=parentid,
        body_pos=body_pos,
        body_quat=body_quat,
        body_jntadr=jntadr,
        body_jntnum=jntnum,
        body_levels=_levels(parentid),
        njnt=njnt,
        jnt_names=jnt_names,
        jnt_bodyid=(m.jnt_bodyid[1:] - 1).astype(np.int32),
        jnt_type=m.jnt_type[1:].astype(np.int32),
        jnt_axis=m.jnt_axis[1:].astype(np.float64),
        jnt_pos=m.jnt_pos[1:].astype(np.float64),
        jnt_range=jnt_range,
        nq=7 + njnt,
        **_geoms(m),
        nfinger=len(finger_names),
        finger_names=finger_names,
        finger_primary=np.array([f.primary for f in spec.fingers], dtype=bool),
        fingertip_bodyid=np.array([body_of[f.tip_body] for f in spec.fingers], dtype=np.int32),
        thumb_fingerid=finger_names.index(spec.thumb),
        ncontact=len(contact_bodyid),
        contact_bodyid=np.array(contact_bodyid, dtype=np.int32),
        contact_pos=np.array(contact_pos, dtype=np.float64).reshape(-1, 3),
        contact_normal=normal,
        contact_fingerid=np.array(contact_fingerid, dtype=np.int32),
        nsphere=0,
        sphere_bodyid=np.zeros(0, dtype=np.int32),
        sphere_pos=np.zeros((0, 3)),
        sphere_radius=np.zeros(0),
        keypoint_bodyid=keypoint_bodyid,
        keypoint_pos=keypoint_pos,
        keypoint_valid=keypoint_valid,
        palm_bodyid=palm_bodyid,
        palm_pos=palm_pos,
        palm_approach=palm_approach,
        palm_thumb=palm_thumb,
        root_from_palm_pos=rfp_pos,
        root_from_palm_quat=rfp_quat,
        init_qpos=init,
        ncoupling=len(spec.couplings),
        coupling_jntid=np.array(
            [[jnt_names.index(c.leader), jnt_names.index(c.follower)] for c in spec.couplings],
            dtype=np.int32,
        ).reshape(-1, 2),
        coupling_ratio=np.array([c.ratio for c in spec.couplings], dtype=np.float64),
    )
    logger.debug("extracted %s: %d bodies, %d joints", spec.name, nbody, njnt)
    return model


def with_spheres(
    model: HandModel, bodyid: np.ndarray, pos: np.ndarray, radius: np.ndarray
) -> HandModel:
    """Return `model` with its collision spheres set (sorted by body id, stable)."""
    order = np.argsort(bodyid, kind="stable")
    return dataclasses.replace(
        model,
        nsphere=len(bodyid),
        sphere_bodyid=np.asarray(bodyid, dtype=np.int32)[order],
        sphere_pos=np.asarray(pos, dtype=np.float64).reshape(-1, 3)[order],
        sphere_radius=np.asarray(radius, dtype=np.float64)[order],
    )


def with_contact_normals(model: HandModel, normal: np.ndarray) -> HandModel:
    """Return `model` with (ncontact, 3) contact normals replaced."""
    return dataclasses.replace(model, contact_normal=np.asarray(normal, dtype=np.float64))
