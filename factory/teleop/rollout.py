"""Physical rollout of a teleop episode in MuJoCo, recorded like a real rig.

The hand root follows a mocap body through the scene's weld (the wrist target), finger
position actuators track the retargeted joint targets, physics runs at the preset's
timestep between control steps, and both targets are interpolated over those steps as a
robot's servo loop interpolates its setpoints: stepped 30 Hz targets would jerk the
0.75 kg hand on its soft weld every control step and set it and its fingers swinging
by a centimetre, into the object. Each control step records the action, hand joint state,
wrist and object poses, a tactile taxel grid per fingertip (normal and shear force from
the contacts on the fingertip's patch) and low-resolution RGB (optionally depth) from
one or two cameras rendered offscreen. The object floats while the hand approaches and
closes, as in the benchmark, and its weight acts from the lift on, so a lift only
succeeds if the grasp carries the object. The weight is a force at the object's centre
of mass, as the benchmark applies its pushes; the hand never feels gravity, since the
arm that carries a real hand holds its weight: switched on for the whole scene, gravity
would drop the 0.75 kg hand on its soft weld by millimetres at the lift, shaking it out
of the grasp it had just made.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass

import mujoco
import numpy as np

from factory.sim.scene import HAND_PREFIX
from factory.sim.types import Scene
from factory.teleop.types import CameraSpec

logger = logging.getLogger(__name__)

GRAVITY = np.array([0.0, 0.0, -9.81])


@dataclass(frozen=True)
class TactilePatch:
    """A fingertip taxel grid in the scene.

    Attributes:
        bodyid: scene body carrying the patch.
        pos: (3,) patch centre in the body frame, m.
        rot: (3, 3) patch axes in the body frame (columns x, y, z; z the outward normal).
        grid: (H, W) taxels, rows along the patch's x, columns along its y.
        size: (height, width) of the patch along x and y, m.
    """

    bodyid: int
    pos: np.ndarray
    rot: np.ndarray
    grid: tuple[int, int]
    size: tuple[float, float]


@dataclass(frozen=True)
class Recording:
    """What one rollout recorded, per control step.

    Attributes:
        t: (T,) time, s.
        action: (T, 7 + njnt) wrist target pose (xyz, quat wxyz) then joint targets.
        qpos: (T, 7 + njnt) hand pose (root, joints).
        qvel: (T, 6 + njnt) hand velocity (root linear, angular, joints).
        wrist_pose: (T, 7) hand root pose, world.
        object_pose: (T, 7) object pose, world.
        tactile: (T, nfinger, H, W, 3) per taxel normal, shear x, shear y force, N.
        images: camera key (`rgb_front`, `depth_front`) -> (T, h, w, 3) uint8 or (T, h, w)
            float32 m.
        init_qpos: (nq,) scene qpos the rollout started from (replaying needs it).
    """

    t: np.ndarray
    action: np.ndarray
    qpos: np.ndarray
    qvel: np.ndarray
    wrist_pose: np.ndarray
    object_pose: np.ndarray
    tactile: np.ndarray
    images: dict[str, np.ndarray]
    init_qpos: np.ndarray


def tactile_patches(scene: Scene, pack) -> list[TactilePatch]:
    """Return the pack's fingertip patches in the scene's finger order.

    Raises:
        ValueError: a patch of the pack names a finger the scene does not have.
    """
    patches = []
    by_finger = {p.finger: p for p in pack.spec.tactile_patches}
    for name in scene.finger_names:
        if name not in by_finger:
            continue
        spec = by_finger[name]
        rot = np.zeros(9)
        mujoco.mju_quat2Mat(rot, np.asarray(spec.frame.quat, dtype=np.float64))
        patches.append(
            TactilePatch(
                bodyid=scene.model.body(HAND_PREFIX + spec.body).id,
                pos=np.asarray(spec.frame.pos, dtype=np.float64),
                rot=rot.reshape(3, 3),
                grid=tuple(spec.grid),
                size=tuple(spec.size),
            )
        )
    return patches


def read_tactile(
    model: mujoco.MjModel, data: mujoco.MjData, patches: list[TactilePatch], grid: tuple[int, int]
) -> np.ndarray:
    """Return the taxel forces of every patch from the current contacts.

    Every contact on a patch's body counts, at the taxel nearest its point (contacts off
    the pad land on the grid's border, as on a skin wrapping the fingertip), split
    bilinearly over the four nearest taxels: its normal force (pressing into the skin)
    and its tangential force along the patch axes (shear).

    Args:
        model: the scene model.
        data: the scene data after a step.
        patches: the fingertip patches.
        grid: (H, W) taxel grid of the output (each patch is resampled to it).

    Returns:
        (npatch, H, W, 3) normal, shear x, shear y force per taxel, N.
    """
    nrow, ncol = grid
    out = np.zeros((len(patches), nrow, ncol, 3))
    if data.ncon == 0:
        return out
    body_patch = {p.bodyid: i for i, p in enumerate(patches)}
    force = np.zeros(6)
    for c in range(data.ncon):
        contact = data.contact[c]
        for geom, sign in ((contact.geom1, -1.0), (contact.geom2, 1.0)):
            patchid = body_patch.get(int(model.geom_bodyid[geom]))
            if patchid is None:
                continue
            patch = patches[patchid]
            mujoco.mj_contactForce(model, data, c, force)
            frame = contact.frame.reshape(3, 3)  # rows: normal (geom1 -> geom2), tangents
            shear = sign * (frame[1:].T @ force[1:3])  # tangential force on this body, world
            body_rot = data.xmat[patch.bodyid].reshape(3, 3)
            world_rot = body_rot @ patch.rot
            local = world_rot.T @ (contact.pos - data.xpos[patch.bodyid] - body_rot @ patch.pos)
            u = np.clip((local[0] / patch.size[0] + 0.5) * nrow - 0.5, 0.0, nrow - 1.0)
            v = np.clip((local[1] / patch.size[1] + 0.5) * ncol - 0.5, 0.0, ncol - 1.0)
            in_patch = world_rot.T @ shear
            _splat(out[patchid], u, v, np.array([abs(force[0]), in_patch[0], in_patch[1]]))
    return out


def _splat(grid: np.ndarray, u: float, v: float, value: np.ndarray) -> None:
    """Add `value` to `grid` (H, W, 3) at fractional cell (u, v) inside it, bilinearly."""
    nrow, ncol = grid.shape[:2]
    u0, v0 = min(int(u), nrow - 1), min(int(v), ncol - 1)
    du, dv = u - u0, v - v0
    for i, wu in ((u0, 1 - du), (min(u0 + 1, nrow - 1), du)):
        for j, wv in ((v0, 1 - dv), (min(v0 + 1, ncol - 1), dv)):
            grid[i, j] += wu * wv * value


def rollout(
    scene: Scene,
    init_qpos: np.ndarray,
    action: np.ndarray,
    gravity_from: int,
    control_dt: float,
    patches: list[TactilePatch],
    tactile_grid: tuple[int, int],
    cameras: tuple[CameraSpec, ...] = (),
    image_size: tuple[int, int] = (64, 64),
    depth: bool = False,
) -> Recording:
    """Execute an episode's actions and record it.

    Args:
        scene: the compiled hand-object scene (`factory.sim.build_scene`).
        init_qpos: (nq,) initial scene qpos (hand at the first wrist target).
        action: (T, 7 + njnt) per control step the wrist target pose then joint targets.
        gravity_from: first control step the object's weight acts on it.
        control_dt: control period, s.
        patches: fingertip tactile patches.
        tactile_grid: (H, W) taxels per patch.
        cameras: cameras to render; none renders nothing.
        image_size: (height, width) of the images.
        depth: also render depth maps.

    Returns:
        The recording.
    """
    model = scene.model
    data = mujoco.MjData(model)
    data.qpos[:] = init_qpos
    nsub = max(int(round(control_dt / model.opt.timestep)), 1)
    mocapid = model.body_mocapid[model.body("mocap").id]
    root = scene.hand_qposadr[:7]
    rootid = int(model.jnt_bodyid[_root_joint(model, scene)])
    dofs = _hand_dofs(model, scene)
    data.mocap_pos[mocapid] = init_qpos[root[:3]]
    data.mocap_quat[mocapid] = init_qpos[root[3:7]]
    saved_gravity = model.opt.gravity.copy()
    model.opt.gravity[:] = 0.0
    weight = model.body_subtreemass[scene.object_bodyid] * GRAVITY
    data.ctrl[:] = scene.ctrl_from_joints @ action[0, 7:]
    mujoco.mj_forward(model, data)
    ramp = np.arange(1, nsub + 1) / nsub  # (nsub,) fraction of the way to the new target
    nstep = len(action)
    rec = {
        "qpos": np.zeros((nstep, len(scene.hand_qposadr))),
        "qvel": np.zeros((nstep, len(dofs))),
        "wrist_pose": np.zeros((nstep, 7)),
        "object_pose": np.zeros((nstep, 7)),
        "tactile": np.zeros((nstep, len(patches), *tactile_grid, 3)),
    }
    renderer = None
    if cameras:
        # Software rendering (OSMesa) pays for every pixel and sample: render at the
        # image size without multisampling.
        model.vis.global_.offheight, model.vis.global_.offwidth = image_size
        model.vis.quality.offsamples = 0
        renderer = mujoco.Renderer(model, *image_size)
        renderer.scene.flags[mujoco.mjtRndFlag.mjRND_SHADOW] = 0
        renderer.scene.flags[mujoco.mjtRndFlag.mjRND_REFLECTION] = 0
    images = {f"rgb_{c.name}": np.zeros((nstep, *image_size, 3), np.uint8) for c in cameras}
    if depth:
        images |= {f"depth_{c.name}": np.zeros((nstep, *image_size), np.float32) for c in cameras}
    lookat = data.qpos[scene.object_qposadr : scene.object_qposadr + 3].copy()
    previous = np.concatenate([init_qpos[root], action[0, 7:]])
    try:
        for k in range(nstep):
            if k == gravity_from:
                data.xfrc_applied[scene.object_bodyid, :3] = weight
            for pos, quat, joints in _interpolate(previous, action[k], ramp):
                data.mocap_pos[mocapid] = pos
                data.mocap_quat[mocapid] = quat
                data.ctrl[:] = scene.ctrl_from_joints @ joints
                mujoco.mj_step(model, data)
            previous = action[k]
            rec["qpos"][k] = data.qpos[scene.hand_qposadr]
            rec["qvel"][k] = data.qvel[dofs]
            rec["wrist_pose"][k] = np.concatenate([data.xpos[rootid], data.xquat[rootid]])
            rec["object_pose"][k] = data.qpos[scene.object_qposadr : scene.object_qposadr + 7]
            rec["tactile"][k] = read_tactile(model, data, patches, tactile_grid)
            if renderer is not None:
                _render(renderer, data, cameras, lookat, depth, images, k)
    finally:
        model.opt.gravity[:] = saved_gravity
        if renderer is not None:
            renderer.close()
    return Recording(
        t=control_dt * np.arange(1, nstep + 1),
        action=action.copy(),
        images=images,
        init_qpos=np.asarray(init_qpos, dtype=np.float64).copy(),
        **rec,
    )


def _interpolate(a: np.ndarray, b: np.ndarray, ramp: np.ndarray):
    """Yield (pos, quat, joints) from action `a` towards `b` (7 + njnt,) at fractions `ramp`.

    Positions and joints linearly, the orientation by normalised linear interpolation in
    the hemisphere of `a` (the steps are a control period apart, a few degrees at most).
    """
    qa = a[3:7]
    qb = b[3:7] if qa @ b[3:7] >= 0.0 else -b[3:7]
    for s in ramp:
        quat = qa + s * (qb - qa)
        yield a[:3] + s * (b[:3] - a[:3]), quat / np.linalg.norm(quat), a[7:] + s * (b[7:] - a[7:])


def _scene_option() -> mujoco.MjvOption:
    """Draw collision geometry only (visual meshes are group 1), as a cheap low-res camera."""
    option = mujoco.MjvOption()
    option.geomgroup[1] = 0
    return option


def _render(renderer, data, cameras, lookat, depth, images, k) -> None:
    option = _scene_option()
    for spec in cameras:
        cam = mujoco.MjvCamera()
        cam.type = mujoco.mjtCamera.mjCAMERA_FREE
        cam.lookat[:] = lookat
        cam.azimuth, cam.elevation, cam.distance = spec.azimuth, spec.elevation, spec.distance
        renderer.update_scene(data, camera=cam, scene_option=option)
        images[f"rgb_{spec.name}"][k] = renderer.render()
        if depth:
            renderer.enable_depth_rendering()
            images[f"depth_{spec.name}"][k] = renderer.render()
            renderer.disable_depth_rendering()


def _root_joint(model: mujoco.MjModel, scene: Scene) -> int:
    """Return the hand root's free joint (the one at the first hand qpos column)."""
    return int(np.flatnonzero(model.jnt_qposadr == scene.hand_qposadr[0])[0])


def _hand_dofs(model: mujoco.MjModel, scene: Scene) -> np.ndarray:
    """Return the dof indices of the hand root (6) and joints, in qpos column order."""
    root = model.jnt_dofadr[_root_joint(model, scene)]
    joints = [
        model.jnt_dofadr[j]
        for j in range(model.njnt)
        if model.jnt_qposadr[j] in set(scene.hand_qposadr[7:].tolist())
    ]
    order = np.argsort([model.jnt_qposadr[model.dof_jntid[d]] for d in joints])
    return np.concatenate([np.arange(root, root + 6), np.asarray(joints)[order]]).astype(int)


def lift_outcome(
    object_pose: np.ndarray,
    wrist_pose: np.ndarray,
    lift_from: int,
    lift_height: float,
    max_slip: float = 0.02,
) -> str:
    """Judge a lift: `none` (success), `diverged`, `dropped` or `slipped`.

    Success needs the object to rise by at least 80 % of `lift_height` between the start
    of the lift and the end of the hold, and to stay within `max_slip` of where it sat in
    the hand's root frame when the lift began.

    Args:
        object_pose: (T, 7) object poses.
        wrist_pose: (T, 7) hand root poses.
        lift_from: first control step of the lift.
        lift_height: the commanded lift, m.
        max_slip: allowed object motion relative to the hand, m.

    Returns:
        The fail reason, `none` for a success.
    """
    if not np.all(np.isfinite(object_pose)):
        return "diverged"
    rise = object_pose[-1, 2] - object_pose[lift_from, 2]
    if rise < 0.8 * lift_height:
        return "dropped"

    def in_hand(k):
        rot = np.zeros(9)
        mujoco.mju_quat2Mat(rot, wrist_pose[k, 3:])
        return rot.reshape(3, 3).T @ (object_pose[k, :3] - wrist_pose[k, :3])

    if np.linalg.norm(in_hand(len(object_pose) - 1) - in_hand(lift_from)) > max_slip:
        return "slipped"
    return "none"
